//! Scriptable mock robot (owned by the robot/sim work).
