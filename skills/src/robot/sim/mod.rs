//! Simulated dVRK (owned by the robot/sim work).
