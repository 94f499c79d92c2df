# Arm primitives on the simulated dVRK: enable both arms, grab a stereo pair, then a small
# pick-and-release motion with PSM1 whose cleanup (open the jaw, back off) also runs if the
# motion fails or is halted.
#
# run: --scene scenes/default.yaml
# expect: success
main: arms
trees:
  arms:
    sequence:
      - parallel:
          - enable_arm: {arm: psm1}
          - enable_arm: {arm: psm2}
      - capture_stereo: {frame: "{frame}"}
      - arm_pose: {arm: psm1, pose: "{start}"}
      - try_catch:
          name: pinch_and_release
          children:
            - open_jaw: {arm: psm1}
            - move_arm_by: {name: approach, arm: psm1, offset: [0, 0, 5mm]}
            - close_jaw: {arm: psm1, measured: "{jaw}"}
            - move_arm_by: {name: lift, arm: psm1, offset: [0, 0, -5mm]}
            - open_jaw: {arm: psm1}
            - sequence:
                name: cleanup
                children:
                  - open_jaw: {arm: psm1}
                  - move_arm: {name: back_to_start, arm: psm1, goal: "{start}"}
