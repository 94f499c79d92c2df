substitute:
  - match: "pickup/**/grasp_thread"
    status: failure
