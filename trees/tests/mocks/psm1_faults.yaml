# PSM1 goes to FAULT on its first move and stays there: every later command is refused.
camera:
  scene: ../../../scenes/easy-7.yaml
arms:
  psm1:
    moves: [{fault: 200ms}]
