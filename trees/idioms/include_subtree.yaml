# Idiom: include and subtree remapping. `include:` brings in the trees of another file
# (relative to this one); `subtree:` calls one of them in its own blackboard scope, with
# `ports:` mapping the subtree's keys to this tree's keys (`"{key}"`) or to literals. Keys the
# call does not map stay private to it: the two calls below do not see each other's `reached`.
#
# run: --scene scenes/default.yaml
# expect: success
main: include_subtree
include: [lib/arm_moves.yaml]
trees:
  include_subtree:
    sequence:
      - parallel:
          - enable_arm: {arm: psm1}
          - enable_arm: {arm: psm2}
      - subtree: {name: nudge_psm1, tree: nudge, ports: {arm: psm1, offset: [5mm, 0, 0], back: [-5mm, 0, 0], reached: "{psm1_reached}"}}
      - subtree: {name: nudge_psm2, tree: nudge, ports: {arm: psm2, offset: [-5mm, 0, 0], back: [5mm, 0, 0]}}
      - log: {message: "PSM1 went to", value: "{psm1_reached}"}
