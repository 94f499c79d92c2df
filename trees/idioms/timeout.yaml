# Idiom: a timeout on a robot motion. `timeout` halts its child when it runs longer than
# `duration`: the move's cleanup holds the arm, and the timeout fails, so a fallback can take
# another way (here a shorter move).
#
# run: --scene scenes/default.yaml
# expect: success
main: timeout
trees:
  timeout:
    sequence:
      - enable_arm: {arm: psm1}
      - fallback:
          - timeout:
              duration: 300ms
              child:
                move_arm_by: {name: too_long, arm: psm1, offset: [80mm, 0, 0]}
          - move_arm_by: {name: short_instead, arm: psm1, offset: [-5mm, 0, 0]}
