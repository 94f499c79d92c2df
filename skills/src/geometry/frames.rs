//! Frames and poses: camera frame conventions, registrations, pose helpers (owned by the robot/sim work).
