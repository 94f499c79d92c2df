# As easy-7.yaml, but PSM1's first close finds nothing: the jaw commands of grasp_thread.yaml
# are open, close (empty), open (the catch), then open and close (holds) on the second attempt.
camera:
  scene: ../../../scenes/easy-7.yaml
arms:
  psm1:
    jaw: [succeed, empty, succeed, succeed, holds]
