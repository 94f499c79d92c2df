main: pickup
trees:
  pickup:
    sequence:
      - retyr:
          max_attempts: 3
          child: {wait: {duration: 1s}}
      - wait: {duraton: 2s}
