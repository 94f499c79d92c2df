# Idiom: a reactive guard halting a move. `reactive_sequence` re-checks its first child (the
# guard) on every tick while the move runs; the moment the guard fails, the running move is
# halted — the arm holds where it is — and the sequence fails. Here a parallel branch stands
# for an operator's stop button, pressed 0.3 s into a 2 s move.
#
# run: --scene scenes/default.yaml
# expect: success
main: reactive_guard
blackboard:
  stop: false
trees:
  reactive_guard:
    sequence:
      - enable_arm: {arm: psm1}
      - parallel:
          - sequence:
              name: stop_button
              children:
                - wait: {duration: 300ms}
                - set: {key: "{stop}", value: true}
          - fallback:
              - reactive_sequence:
                  name: guarded
                  children:
                    - check: {name: not_stopped, key: "{stop}", op: "==", value: false}
                    - move_arm_by: {name: long_move, arm: psm1, offset: [80mm, 0, 0]}
              - log: {message: "the guard halted the move; the arm holds where it was"}
