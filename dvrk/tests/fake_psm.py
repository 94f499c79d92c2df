#!/usr/bin/env python3
"""A fake dVRK PSM for the dvrk backend's tests: the CRTK topics of one arm under
/<name>/ with the protocol edge cases seen on the real dVRK software.

Usage: fake_psm.py --name PSM1 [--mode MODE] [--tool-type-request]

Modes (what happens on move_cp):
  normal       busy at once, moves at 5 cm/s, idle at the goal, goal_reached true
  ik_error     never busy: error "inverse kinematics failed" and goal_reached false
  fault        busy, then FAULT halfway with an error
  unreachable  busy forever (stops at its limit), no error, no warning
  not_ready    only the warning "<name>: move_cp, arm not ready"
  zero_stamps  moves, but from the first move on measured_cp has zero stamps
  stale        moves; right after idle, one measured_cp of the old pose with an old stamp
  drop_link    busy, then the process exits halfway (the link drops)
  wrong_md5    measured_cp is a geometry_msgs/PoseStamped of another definition (MD5 sum)
  wrong_type   measured_cp is published as crtk_msgs/StringStamped

Every command received is printed as one JSON line on stdout. The node exits when its
parent process is gone.
"""
import argparse
import json
import math
import os
import sys
import threading
import time

import rospy
from std_msgs.msg import Bool, Empty, String
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from crtk_msgs.msg import OperatingState, StringStamped

RATE_HZ = 100.0
SPEED_M_S = 0.05
JAW_SPEED = 2.0


class OtherPoseStamped(PoseStamped):
    """Same name and wire format, another definition: what an out-of-date package sends."""
    _md5sum = "0123456789abcdef0123456789abcdef"


def log(**kw):
    sys.stdout.write(json.dumps(kw) + "\n")
    sys.stdout.flush()


class FakePsm:
    def __init__(self, name, mode, tool_type_request):
        self.name, self.mode = name, mode
        self.lock = threading.RLock()
        self.state, self.homed, self.busy = "DISABLED", False, False
        self.pos = [0.0, 0.0, -0.1]
        self.quat = [0.0, 0.0, 0.0, 1.0]
        self.goal = None
        self.jaw, self.jaw_goal = 0.0, None
        self.tool_needed = tool_type_request
        self.zero = False
        self.stale_pending = None
        self.moves = 0
        ns = "/" + name + "/"
        latched = dict(queue_size=10, latch=True)
        self.p_state = rospy.Publisher(ns + "operating_state", OperatingState, **latched)
        if mode == "wrong_type":
            self.p_cp = rospy.Publisher(ns + "measured_cp", StringStamped, queue_size=1)
        elif mode == "wrong_md5":
            self.p_cp = rospy.Publisher(ns + "measured_cp", OtherPoseStamped, queue_size=1)
        else:
            self.p_cp = rospy.Publisher(ns + "measured_cp", PoseStamped, queue_size=1)
        self.p_sp = rospy.Publisher(ns + "setpoint_cp", PoseStamped, queue_size=1)
        self.p_jaw = rospy.Publisher(ns + "jaw/measured_js", JointState, queue_size=1)
        self.p_error = rospy.Publisher(ns + "error", String, **latched)
        self.p_warning = rospy.Publisher(ns + "warning", String, **latched)
        self.p_status = rospy.Publisher(ns + "status", String, **latched)
        self.p_goal = rospy.Publisher(ns + "goal_reached", Bool, **latched)
        rospy.Subscriber(ns + "state_command", StringStamped, self.on_state, queue_size=1)
        rospy.Subscriber(ns + "move_cp", PoseStamped, self.on_move, queue_size=1)
        rospy.Subscriber(ns + "servo_cp", PoseStamped, self.on_servo, queue_size=1)
        rospy.Subscriber(ns + "jaw/move_jp", JointState, self.on_jaw, queue_size=1)
        rospy.Subscriber(ns + "hold", Empty, self.on_hold, queue_size=1)
        rospy.Subscriber(ns + "set_tool_type", String, self.on_tool, queue_size=1)
        self.publish_state()

    def publish_state(self):
        m = OperatingState()
        m.header.stamp = rospy.Time.now()
        m.state, m.is_homed, m.is_busy = self.state, self.homed, self.busy
        self.p_state.publish(m)

    def set_state(self, state=None, homed=None, busy=None):
        with self.lock:
            if state is not None:
                self.state = state
            if homed is not None:
                self.homed = homed
            if busy is not None:
                self.busy = busy
            self.publish_state()

    # commands
    def on_state(self, m):
        log(cmd="state_command", value=m.string)
        if m.string == "enable":
            threading.Timer(0.02, lambda: self.set_state("ENABLED")).start()
        elif m.string == "disable":
            self.set_state("DISABLED", busy=False)
        elif m.string == "home":
            threading.Thread(target=self.home, daemon=True).start()

    def home(self):
        # Several busy pairs: the arm, then the tool engagement.
        for _ in range(2):
            self.set_state(busy=True)
            time.sleep(0.05)
            self.set_state(busy=False)
            time.sleep(0.02)
        self.set_state(homed=True)
        if self.tool_needed:
            self.p_warning.publish(String(data=self.name + ": tool type requested from user"))

    def on_tool(self, m):
        log(cmd="set_tool_type", value=m.data)
        self.tool_needed = False

    def on_move(self, m):
        p, q = m.pose.position, m.pose.orientation
        log(cmd="move_cp", goal=[p.x, p.y, p.z])
        with self.lock:
            if self.state != "ENABLED" or not self.homed or self.mode == "not_ready":
                self.p_warning.publish(String(data=self.name + ": move_cp, arm not ready"))
                return
            if self.mode == "ik_error":
                self.p_error.publish(String(data=self.name + ": move_cp, inverse kinematics failed"))
                self.p_goal.publish(Bool(data=False))
                return
            self.moves += 1
            self.start_pos = list(self.pos)
            self.goal = [p.x, p.y, p.z]
            self.quat = [q.x, q.y, q.z, q.w]
            self.busy = True
            self.publish_state()

    def on_servo(self, m):
        p = m.pose.position
        log(cmd="servo_cp", goal=[p.x, p.y, p.z])
        with self.lock:
            if self.state == "ENABLED" and self.homed:
                self.pos = [p.x, p.y, p.z]

    def on_jaw(self, m):
        log(cmd="jaw/move_jp", value=list(m.position))
        with self.lock:
            if self.state != "ENABLED" or not self.homed:
                self.p_warning.publish(String(data=self.name + ": jaw/move_jp, arm not ready"))
                return
            if m.position:
                self.jaw_goal = m.position[0]
                self.busy = True
                self.publish_state()

    def on_hold(self, _m):
        log(cmd="hold")
        with self.lock:
            self.goal, self.jaw_goal = None, None
            if self.busy:
                self.busy = False
                self.publish_state()

    # the 100 Hz loop
    def step(self, dt):
        with self.lock:
            if self.goal is not None:
                d = [g - c for g, c in zip(self.goal, self.pos)]
                dist = math.sqrt(sum(x * x for x in d))
                total = math.sqrt(sum((g - s) ** 2 for g, s in zip(self.goal, self.start_pos)))
                travelled = math.sqrt(sum((c - s) ** 2 for c, s in zip(self.pos, self.start_pos)))
                if self.mode == "fault" and travelled >= 0.5 * total:
                    self.goal = None
                    self.p_error.publish(String(data=self.name + ": encoder/potentiometer consistency check failed"))
                    self.state, self.busy = "FAULT", False
                    self.publish_state()
                elif self.mode == "drop_link" and travelled >= 0.5 * total:
                    log(event="dropping the link")
                    os._exit(0)
                elif self.mode == "unreachable" and travelled >= 0.5 * total:
                    pass  # at its joint limit: stays busy, no error, no warning
                else:
                    stepd = SPEED_M_S * dt
                    if dist <= stepd:
                        old = (list(self.pos), rospy.Time.now() - rospy.Duration(0.05))
                        self.pos = list(self.goal)
                        self.goal = None
                        self.busy = False
                        self.publish_state()
                        self.p_goal.publish(Bool(data=True))
                        if self.mode == "stale":
                            self.stale_pending = old
                        if self.mode == "zero_stamps":
                            self.zero = True
                    else:
                        self.pos = [c + x / dist * stepd for c, x in zip(self.pos, d)]
            if self.jaw_goal is not None:
                e = self.jaw_goal - self.jaw
                if abs(e) <= JAW_SPEED * dt:
                    self.jaw, self.jaw_goal = self.jaw_goal, None
                    self.busy = False
                    self.publish_state()
                else:
                    self.jaw += math.copysign(JAW_SPEED * dt, e)
            # A FAULTed arm still reports where it is; a DISABLED one does not.
            publishing = self.state in ("ENABLED", "FAULT") and self.homed and not self.tool_needed
            pos, quat, jaw, zero = list(self.pos), list(self.quat), self.jaw, self.zero
            stale, self.stale_pending = self.stale_pending, None
        if not publishing:
            return
        now = rospy.Time(0) if zero else rospy.Time.now()
        if stale is not None:
            self.p_cp.publish(self.pose(stale[0], quat, stale[1]))
        if self.mode == "wrong_type":
            s = StringStamped()
            s.header.stamp = now
            self.p_cp.publish(s)
        else:
            self.p_cp.publish(self.pose(pos, quat, now))
        self.p_sp.publish(self.pose(pos, quat, now))
        js = JointState()
        js.header.stamp = now
        js.name, js.position = ["jaw"], [jaw]
        self.p_jaw.publish(js)

    @staticmethod
    def pose(pos, quat, stamp):
        m = PoseStamped()
        m.header.stamp = stamp
        m.header.frame_id = "PSM_base"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w) = quat
        return m


def watch_parent():
    parent = os.getppid()
    while True:
        time.sleep(0.2)
        if os.getppid() != parent:
            os._exit(0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--name", default="PSM1")
    ap.add_argument("--mode", default="normal")
    ap.add_argument("--tool-type-request", action="store_true")
    a = ap.parse_args(rospy.myargv()[1:])
    threading.Thread(target=watch_parent, daemon=True).start()
    rospy.init_node("fake_" + a.name.lower(), anonymous=True, disable_signals=True)
    psm = FakePsm(a.name, a.mode, a.tool_type_request)
    log(event="ready", name=a.name, mode=a.mode)
    dt = 1.0 / RATE_HZ
    nxt = time.time()
    while not rospy.is_shutdown():
        psm.step(dt)
        nxt += dt
        time.sleep(max(0.0, nxt - time.time()))


if __name__ == "__main__":
    main()
