main: pickup
trees:
  pickup:
    retry:
      max_attempts: 3
      attempt: "{attempt}"
      child:
        sequence:
          - wait: {name: reconstruct, duration: 10ms}
          - wait: {name: grasp_thread, duration: 10ms}
