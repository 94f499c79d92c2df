# The mock robot seeing the simulator's Easy scene (seed 0): the camera returns its rendered
# pair, the arms have its registrations and start poses; every command succeeds after 10 ms
# and a closing jaw holds what it closes on.
camera:
  scene: ../../../scenes/easy-7.yaml
  seed: 0
