trees:
  long:
    try_catch:
      - wait: {name: long_work, duration: 30s}
      - wait: {name: retract, duration: 50ms}
