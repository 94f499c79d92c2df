# PSM1's first move is refused by inverse kinematics; the next ones succeed.
arms:
  psm1:
    moves: [{unreachable: joint limit}]
