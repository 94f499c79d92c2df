# Arms only (a grey camera): for trees whose perception is substituted.
arms:
  psm1:
    start: [-10mm, 0, 100mm]
  psm2:
    start: [10mm, 0, 100mm]
