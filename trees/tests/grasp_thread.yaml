# Tests of trees/grasp_thread.yaml (`reel test trees/tests/*.yaml`; run by the test suite).
# The simulator case checks the world (no pinch); the mock cases script a miss and a fault
# and check the commands the tree sent; the last runs the grasp logic with perception
# substituted by fixed outputs.
tree: ../grasp_thread.yaml
cases:
  - name: grasps the thread at the first attempt on the simulator
    backend: {scene: ../../scenes/easy-7.yaml, seed: 0}
    expect:
      status: success
      blackboard: {attempt: 1, arm: psm1}
      events: {capture: 1, pinch: 0, empty_close: 0}
      time: "< 10s"

  - name: a missed grasp opens the jaw, backs off and tries again
    backend: {mock: mocks/miss_once.yaml}
    expect:
      status: success
      blackboard: {attempt: 2}
      commands:
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, jaw_move: -20deg}

  - name: a faulted arm fails every attempt
    backend: {mock: mocks/psm1_faults.yaml}
    expect:
      status: failure
      reason: FAULT
      blackboard: {attempt: 3}

  - name: a close on nothing fails jaw_holds with the reason code empty_grasp
    backend: {mock: mocks/miss_once.yaml}
    node:
      sequence:
        - open_jaw: {arm: psm1}
        - close_jaw: {arm: psm1}
        - jaw_holds: {arm: psm1}
    expect:
      status: failure
      reason: empty_grasp

  - name: a faulted arm's failure carries the reason code arm_fault
    backend: {mock: mocks/psm1_faults.yaml}
    node: {move_arm_by: {arm: psm1, offset: [0, 0, 5mm]}}
    expect:
      status: failure
      reason: arm_fault

  - name: one attempt alone
    run: grasp_once
    backend: {mock: mocks/easy-7.yaml}
    expect:
      status: success
      blackboard: {arm: psm1}

  - name: the grasp logic with perception substituted
    run: grasp_once
    backend: {mock: mocks/no_camera.yaml}
    substitute:
      - match: reconstruct
        status: success
        outputs: {thread_length: 48mm}
      - match: select_grasp
        status: success
        outputs: {grasp: [-5mm, 0, 95mm], pre_grasp: [-5mm, 0, 80mm]}
    expect:
      status: success
      blackboard: {thread_length: {value: 48mm, tolerance: 0.1mm}}
      commands:
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: [-5mm, 0, 80mm], tolerance: 0.1mm}
        - {arm: psm1, move_cp: [-5mm, 0, 95mm], tolerance: 0.1mm}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, move_cp: [-5mm, 0, 80mm], tolerance: 0.1mm}

  - name: a missed grasp backs off along the approach, to the pre-grasp point
    run: grasp_once
    backend: {mock: mocks/no_camera_miss.yaml}
    substitute:
      - match: reconstruct
        status: success
        outputs: {thread_length: 48mm}
      - match: select_grasp
        status: success
        outputs: {grasp: [-5mm, 0, 95mm], pre_grasp: [-5mm, 0, 75mm]}
    expect:
      status: failure
      commands:
        - {arm: psm1, move_cp: [-5mm, 0, 75mm], tolerance: 0.1mm}
        - {arm: psm1, move_cp: [-5mm, 0, 95mm], tolerance: 0.1mm}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: [-5mm, 0, 75mm], tolerance: 0.1mm}
