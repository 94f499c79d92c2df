# Grasp the thread 3 cm from the needle with PSM1 and lift it (for `reel sim step`).
steps:
  - {arm: psm1, jaw_rad: 0.8}
  - {arm: psm1, move_to_thread: 0.0667, offset_m: [0, 0, 0.01]}
  - {arm: psm1, move_to_thread: 0.0667}
  - {arm: psm1, jaw_rad: -0.3}
  - {arm: psm1, move_to_thread: 0.0667, offset_m: [0, 0, 0.04]}
  - {wait_s: 1.0}
  # Refused by the safety filter (below the tissue): the arm does not move.
  - {arm: psm1, move_to_m: [0.0, 0.0, -0.01]}
