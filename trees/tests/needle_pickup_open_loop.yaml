# Tests of trees/needle_pickup_open_loop.yaml (Algorithm 1, no recovery; run by the test
# suite). On the simulator the pickup ends with a handoff and no pinch; on the mock the
# commands follow the method's order and a missed handoff ends the run with its reason code;
# with perception substituted, no grasp candidate ends it at once with `no_candidate`.
tree: ../needle_pickup_open_loop.yaml
cases:
  - name: picks the needle up on the Easy scene
    backend: {scene: ../../scenes/easy-7.yaml, seed: 0}
    expect:
      status: success
      blackboard: {arm: psm1, holder: psm2, handoffs: 1, height: {value: 50.7mm, tolerance: 0.1mm}}
      # the handoff's jaw closes on the needle's swage end rather than the thread beside it
      events: {capture: 1, needle_grasp: 1, pinch: 0, empty_close: 0}

  - name: grasp, streamed lift, lengthening and a handoff, in order, on the mock
    backend: {mock: mocks/easy-7.yaml}
    expect:
      status: success
      blackboard: {holder: psm2, handoffs: 1}
      commands:
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, servo_cp: ~}
        - {arm: psm2, jaw_move: 60deg}
        - {arm: psm2, servo_cp: ~}
        - {arm: psm2, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, servo_cp: ~}
        - {arm: psm2, servo_cp: ~}

  - name: a missed handoff ends the open-loop run with handoff_missed, the holder still holding
    backend: {mock: mocks/easy-7-handoff-missed.yaml}
    expect:
      status: failure
      reason: handoff_missed
      blackboard: {holder: psm1, handoffs: 0}

  - name: no grasp candidate ends the run at once with no_candidate
    backend: {mock: mocks/no_camera.yaml}
    substitute:
      - match: reconstruct
        status: success
      - match: select_grasp
        status: failure
        reason: no safe grasp point
        code: no_candidate
    expect:
      status: failure
      reason: no_candidate
