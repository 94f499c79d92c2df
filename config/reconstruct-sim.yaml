# Perception settings for the simulated dVRK's renders: a blue thread on pink tissue
# (OpenCV hue 0..180; blue is about 120). Every other setting keeps its default
# (docs/perception.md lists them).
segmentation:
  appearance: {kind: coloured, hue_min: 100, hue_max: 140, sat_min: 80, val_min: 30}
  median_px: 3
