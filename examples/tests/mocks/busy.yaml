# PSM1's first move never finishes (until it is halted).
arms:
  psm1:
    moves: [busy]
