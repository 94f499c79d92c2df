# A library of small trees for other files to `include`: `library: true` says it has no tree to
# run on its own, so `reel check` checks each tree as a subtree (its keys are its interface). Each
# is called with `subtree:` and gets its inputs through `ports:` — or run one alone with
# `reel run trees/idioms/lib/arm_moves.yaml --tree nudge --set arm=psm1 --set offset=[5mm,0,0] --set back=[-5mm,0,0]`.
library: true
trees:
  # Open the jaw, move by `offset`, and come back. Ports: `arm`, `offset`.
  nudge:
    sequence:
      - open_jaw: {arm: "{arm}"}
      - move_arm_by: {name: out, arm: "{arm}", offset: "{offset}"}
      - arm_pose: {arm: "{arm}", pose: "{reached}"}
      - move_arm_by: {name: back, arm: "{arm}", offset: "{back}"}
