# The idioms of trees/idioms/ checked by what they do, on the backend's clock: the timeout and
# the guard run on simulated time (no `--time-scale` needed); the library's subtree runs alone
# with its inputs on the mock.
cases:
  - name: timeout halts the long move on simulated time and the fallback moves instead
    tree: ../idioms/timeout.yaml
    backend: {scene: ../../scenes/default.yaml}
    expect:
      status: success
      events: {pinch: 0}
      time: "< 3s"

  - name: a reactive guard halts a running move
    tree: ../idioms/reactive_guard.yaml
    backend: {scene: ../../scenes/default.yaml}
    expect:
      status: success
      blackboard: {stop: true}

  - name: retry waits 100 ms then 200 ms between attempts
    tree: ../idioms/retry_with_backoff.yaml
    expect:
      status: success
      blackboard: {attempt: 3}
      time: ">= 0.3s"

  - name: a library subtree runs alone with its inputs
    tree: ../idioms/lib/arm_moves.yaml
    run: nudge
    inputs: {arm: psm1, offset: [5mm, 0, 0], back: [-5mm, 0, 0]}
    backend: {mock: ../../examples/tests/mocks/arms.yaml}
    expect:
      status: success
      blackboard: {reached: {value: [-5mm, 0, 100mm], tolerance: 0.01mm}}
      commands:
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: [-5mm, 0, 100mm], tolerance: 0.01mm}
        - {arm: psm1, move_cp: [-10mm, 0, 100mm], tolerance: 0.01mm}
