# As easy-7.yaml, but PSM2's first close finds nothing: in needle_pickup_open_loop.yaml PSM1
# grasps the thread, and PSM2's first handoff (open, close) closes on nothing.
camera:
  scene: ../../../scenes/easy-7.yaml
  seed: 0
arms:
  psm2:
    jaw: [succeed, empty]
