# Perception settings for the simulated dVRK's renders: a blue thread on pink tissue
# (OpenCV hue 0..180; blue is about 120). Saturation ≥ 100: the instrument shaft is a
# blue-grey of saturation ≈ 77 (median), the thread ≥ 122 (5th percentile), and with camera
# noise a threshold of 80 let the shaft speckle into the mask. No median filter of the mask
# (median_px 0): with the dVRK-like camera (f ≈ 883 px, the camera ≈ 0.15 m away) the 2-0
# thread is 1–2 px wide in the hue band, and a 3-px median cut it into dashes wherever it was
# one pixel thick (docs/perception.md, simulated dVRK renders); isolated noise specks are
# removed by the component-size rule. Every other setting keeps its default
# (docs/perception.md lists them).
segmentation:
  appearance: {kind: coloured, hue_min: 100, hue_max: 140, sat_min: 100, val_min: 30}
  median_px: 0
