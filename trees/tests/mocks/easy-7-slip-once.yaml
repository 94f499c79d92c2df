# As easy-7.yaml, but PSM1's first grasp slips 0.5 s after closing (during the circular lift):
# open, close (holds, then slips), then every later jaw command succeeds and holds.
camera:
  scene: ../../../scenes/easy-7.yaml
  seed: 0
arms:
  psm1:
    jaw: [succeed, {slip: 500ms}]
