# CRTK operating state (crtk_msgs 1.x): DISABLED, ENABLED, PAUSED, FAULT or UNDEFINED,
# whether the arm is homed and whether it is executing a motion.
Header header
string state
bool is_homed
bool is_busy
