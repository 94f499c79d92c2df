# As no_camera.yaml, but PSM1's first close finds nothing: for the back-off after a miss.
arms:
  psm1:
    start: [-10mm, 0, 100mm]
    jaw: [succeed, empty]
  psm2:
    start: [10mm, 0, 100mm]
