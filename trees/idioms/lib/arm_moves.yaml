# A library of small trees for other files to `include` (no `main:`): each is called with
# `subtree:` and gets its inputs through `ports:`.
trees:
  # Open the jaw, move by `offset`, and come back. Ports: `arm`, `offset`.
  nudge:
    sequence:
      - open_jaw: {arm: "{arm}"}
      - move_arm_by: {name: out, arm: "{arm}", offset: "{offset}"}
      - arm_pose: {arm: "{arm}", pose: "{reached}"}
      - move_arm_by: {name: back, arm: "{arm}", offset: "{back}"}
