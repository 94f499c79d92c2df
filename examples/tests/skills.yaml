# Unit tests of the arm skills on the scriptable mock robot: each case runs one node (or a small
# tree around it) with the arm's outcomes scripted in mocks/, and checks the status, the reason,
# the blackboard and the commands the skill sent. `reel test examples/tests/skills.yaml`; the
# test suite runs it. The same checks written in Rust are in examples/mock_skill_test.rs.
backend: {mock: mocks/arms.yaml}
cases:
  - name: move_arm_by moves in steps of at most 20 mm and reports where it got
    node: {move_arm_by: {arm: psm1, offset: [0, 0, 30mm], reached: "{reached}"}}
    expect:
      status: success
      blackboard: {reached: {value: [-10mm, 0, 130mm], tolerance: 0.01mm}}
      commands:
        - {arm: psm1, move_cp: [-10mm, 0, 115mm], tolerance: 0.01mm}
        - {arm: psm1, move_cp: [-10mm, 0, 130mm], tolerance: 0.01mm}

  - name: a move refused by inverse kinematics is retried with the same goal
    backend: {mock: mocks/ik_once.yaml}
    node:
      retry:
        max_attempts: 2
        child: {move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}}
    expect:
      status: success
      commands:
        - {arm: psm1, move_cp: [-10mm, 0, 105mm], tolerance: 0.01mm}
        - {arm: psm1, move_cp: [-10mm, 0, 105mm], tolerance: 0.01mm}

  - name: a faulted arm fails the move, and the retry cannot hide it
    backend: {mock: mocks/fault.yaml}
    node:
      retry:
        max_attempts: 2
        child: {move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}}
    expect:
      status: failure
      reason: arm in FAULT
      commands:
        - {arm: psm1, move_cp: [-10mm, 0, 105mm], tolerance: 0.01mm}

  - name: a timeout halts a move that never ends, and the arm holds
    backend: {mock: mocks/busy.yaml}
    node:
      timeout:
        duration: 200ms
        child: {move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}}
    expect:
      status: failure
      reason: timeout
      time: "< 0.25s"
      commands:
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, cancelled: ~}
        - {arm: psm1, hold: ~}

  - name: a grasp that slips is caught by a later check
    backend: {mock: mocks/slip.yaml}
    node:
      sequence:
        - close_jaw: {arm: psm1}
        - jaw_holds: {name: holds_at_once, arm: psm1}
        - move_arm_by: {name: lift, arm: psm1, offset: [0, 0, -10mm]}
        - move_arm_by: {name: lift_more, arm: psm1, offset: [0, 0, -10mm]}
        - jaw_holds: {name: still_holding, arm: psm1}
    expect:
      status: failure
      reason: still_holding
      time: ">= 0.5s"
      commands:
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, slipped: ~}

  - name: a cleanup that reads a key its task never wrote fails there, not the run
    backend: {mock: mocks/fault.yaml}
    node:
      try_catch:
        - move_arm_by: {arm: psm1, offset: [0, 0, 5mm], reached: "{reached}"}
        - move_arm: {name: back_to_reached, arm: psm1, goal: "{reached}"}
    expect:
      status: failure
      reason: missing_input
      blackboard: {reached: ~}
