substitute:
  - match: grasp_thread
    statuses: [failure, failure, success]
    after: 5ms
