# PSM1 faults 50 ms into its first move and stays in FAULT.
arms:
  psm1:
    moves: [{fault: 50ms}]
