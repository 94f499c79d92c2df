# Both arms enabled at their default poses (PSM1 at [-10mm, 0, 100mm], PSM2 at [10mm, 0, 100mm],
# identity registrations), every command succeeding after 10 ms.
arms:
  psm1: {}
  psm2: {}
