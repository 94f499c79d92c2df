# As easy-7.yaml, but PSM1's first close lands on tissue: the jaw stops at 0.2 rad, wider than a
# thread stops it, which needle_pickup.yaml's `jaw_holds` (max_angle 6°) reads as a pinch.
camera:
  scene: ../../../scenes/easy-7.yaml
  seed: 0
arms:
  psm1:
    jaw: [succeed, pinch]
