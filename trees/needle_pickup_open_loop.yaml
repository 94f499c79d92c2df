# Needle pickup by reeling in the thread, open loop: the paper's Algorithm 1 as it ran in its
# trials, with no recovery (the baseline for the recovery tree). docs/method.md §1–7:
# perceive the thread and the tissue, select the grasp point (which gives threadLength, the
# thread from the needle to it), grasp, lift on the arc about the needle end, lengthen along
# the tissue normal, then fish down the hanging thread with both arms until the holder is
# within 10 mm of the needle. Any failure ends the run with its reason code. Without a needle
# locator the holder's distance to the needle is estimated from the thread reeled in, so fishing
# asks for 5 mm on that estimate to keep the true distance within the paper's 10 mm
# (skills/tests/pickup_sim.rs checks it against the simulator's ground truth).
#
# run: --scene scenes/easy-7.yaml
# expect: success
# The settings the ablations of docs/trials.md change (`reel trials --ablate …`, or `--set`):
# δr and eq. 10's depth bound (reliability-aware selection), δs (pinch avoidance), the lift.
blackboard:
  min_reliability: 0.4
  use_depth_bound: true
  safety_margin: 1mm
  lift: circular
main: needle_pickup_open_loop
trees:
  needle_pickup_open_loop:
    sequence:
      name: root
      children:
        - parallel:
            name: enable
            children:
              - enable_arm: {arm: psm1}
              - enable_arm: {arm: psm2}
        - sequence:
            name: perceive
            children:
              - capture_stereo: {frame: "{frame}"}
              - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
              - select_grasp: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", arc_length: "{thread_length}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}"}
              - closest_arm: {pose: "{grasp}", arm: "{arm}"}
        - sequence:
            name: grasp
            children:
              - open_jaw: {arm: "{arm}"}
              - move_arm: {name: to_pre_grasp, arm: "{arm}", goal: "{pre_grasp}"}
              - move_arm: {name: to_grasp, arm: "{arm}", goal: "{grasp}"}
              - close_jaw: {arm: "{arm}"}
              - jaw_holds: {name: grasped, arm: "{arm}"}
        - sequence:
            name: lift
            children:
              - if_then_else:
                  name: lift
                  children:
                    - check: {key: "{lift}", value: direct}
                    - direct_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}
                    - circular_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}", radius: "{lift_radius}"}
              - jaw_holds: {name: still_holding, arm: "{arm}", code: slipped}
              - lengthen: {arm: "{arm}", tissue: "{tissue}", distance: 40mm, h_workspace: 60mm, height: "{height}"}
        - fishing:
            arm: "{arm}"
            tissue: "{tissue}"
            thread_length: "{thread_length}"
            h_workspace: 60mm
            reach: 5mm
            steps: "{handoffs}"
            holder: "{holder}"
            needle_distance: "{needle_distance}"
        - log: {message: "needle reached: holder and its distance to the needle", value: "{needle_distance}"}
