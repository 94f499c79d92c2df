# Idiom: both arms at once. `parallel` ticks its children together; each arm skill holds its
# arm as a resource, so two nodes never command the same arm, while the two arms move at the
# same time. `success_count: -1` (the default) waits for every child.
#
# run: --scene scenes/default.yaml
# expect: success
main: parallel_arms
trees:
  parallel_arms:
    sequence:
      - parallel:
          name: enable_both
          children:
            - enable_arm: {arm: psm1}
            - enable_arm: {arm: psm2}
      - parallel:
          name: spread
          children:
            - move_arm_by: {arm: psm1, offset: [-10mm, 0, 0]}
            - move_arm_by: {arm: psm2, offset: [10mm, 0, 0]}
      - parallel:
          name: back
          children:
            - move_arm_by: {arm: psm1, offset: [10mm, 0, 0]}
            - move_arm_by: {arm: psm2, offset: [-10mm, 0, 0]}
