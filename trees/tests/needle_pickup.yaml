# Tests of trees/needle_pickup.yaml, the pickup with recovery (run by the test suite): one case
# per recovery branch, each forcing its failure on the mock (a scripted empty close, pinch, slip
# or missed handoff), and the simulator cases. The mock's camera shows the scene as it started
# (the thread and needle on the tissue, whatever the arms do), so on the mock fishing does not
# look (`look: false`) and the run ends at the pickup (`grasp_needle: false`): its images could
# not show the hanging thread or the needle under the holder.
tree: ../needle_pickup.yaml
cases:
  - name: picks the needle up on the Easy scene at the first attempt
    backend: {scene: ../../scenes/easy-7.yaml, seed: 0}
    expect:
      status: success
      blackboard: {attempt: 1, holder: psm2, grasp_index: 36}
      # the thread grasped, handed over once; then the free jaw takes the needle on its body
      # (grasp_needle): its first close pushes the needle aside (the one close on nothing),
      # the second, from a fresh look, takes it
      events: {capture: 2, needle_grasp: 1, pinch: 0, empty_close: 1}

  # (the thread hanging outside the cone, and the handoff closing on it there, is
  # skills/src/manipulation/hanging_thread.rs's unit tests; on this scene it hangs inside)
  - name: on the Medium scene the handoff looks at the hanging thread and catches it
    backend: {scene: ../../scenes/medium-7.yaml, seed: 0}
    # the pickup alone, with the paper's eq. 10
    inputs: {grasp_needle: false, height_along_normal: false, safety_margin: 1mm}
    expect:
      status: success
      blackboard: {attempt: 1, holder: psm2, cone_escapes: 0}
      events: {capture: 2, pinch: 0, empty_close: 0}

  - name: on the Medium scene the holder is brought into the view before the look, and the handoff picks the needle up
    backend: {scene: ../../scenes/medium-7.yaml, seed: 0}
    # the pickup alone, with the tree's settings: after lengthening the holder and the goal
    # 42 mm under it are above the image; the holder moves 21 mm towards the optical axis, the
    # look finds the thread 35 mm under it and the handoff closes there; the holder ends 7.8 mm
    # from the swage, 4.1 mm by its own estimate (docs/method.md §7, "Into the view")
    inputs: {grasp_needle: false}
    expect:
      status: success
      blackboard: {attempt: 1, holder: psm2, cone_escapes: 0, needle_distance: {value: 4.1mm, tolerance: 0.1mm}}
      events: {capture: 2, pinch: 0, empty_close: 0}

  - name: an empty grasp is released and excluded, and the next attempt grasps elsewhere
    backend: {mock: mocks/miss_once.yaml}
    inputs: {look: false, grasp_needle: false}
    expect:
      status: success
      blackboard: {attempt: 2, exclude: GraspExclusions, grasp_index: 32}
      commands:
        - {arm: psm1, jaw_move: 30deg}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, jaw_move: 30deg}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, servo_cp: ~}

  - name: a thread that slips out during the lift is released and excluded, and grasped elsewhere
    backend: {mock: mocks/easy-7-slip-once.yaml}
    inputs: {look: false, grasp_needle: false}
    expect:
      status: success
      blackboard: {attempt: 2, grasp_index: 32}
      commands:
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, servo_cp: ~}
        - {arm: psm1, slipped: ~}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, jaw_move: -20deg}

  - name: a grasp that pinches tissue is released, the arms parked, the point excluded, and the next attempt grasps elsewhere
    backend: {mock: mocks/easy-7-pinch-once.yaml}
    inputs: {look: false, grasp_needle: false}
    expect:
      status: success
      blackboard: {attempt: 2, exclude: GraspExclusions, grasp_index: 32}
      commands:
        - {arm: psm1, jaw_move: 30deg}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, jaw_move: 30deg}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, servo_cp: ~}

  - name: a missed handoff is answered by fishing on from the holder lower on the thread
    backend: {mock: mocks/easy-7-handoff-missed.yaml}
    inputs: {look: false, grasp_needle: false}
    expect:
      status: success
      blackboard: {attempt: 1, holder: psm2}
      commands:
        - {arm: psm2, jaw_move: 60deg}
        - {arm: psm2, jaw_move: -20deg}
        - {arm: psm2, jaw_move: 60deg}
        - {arm: psm2, jaw_move: 60deg}
        - {arm: psm2, jaw_move: -20deg}
        - {arm: psm1, jaw_move: 60deg}

  - name: where no point is clear of the tissue by its depth bound, the tree grasps under the thread
    backend: {mock: mocks/easy-7.yaml}
    inputs: {look: false, grasp_needle: false}
    substitute:
      - match: select_grasp
        status: failure
        reason: no safe grasp point
        code: no_candidate
    expect:
      status: success
      # nearer the needle than the depth bound's choice (sample 36; the cases above take 32 the
      # same way once that point is excluded): there the thread is within δs + k̄'s depth of
      # the tissue but 1 mm clear of the tips at δs
      blackboard: {attempt: 1, holder: psm2, grasp_index: 32}
      commands:
        - {arm: psm1, jaw_move: 30deg}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, move_cp: ~}
        - {arm: psm1, jaw_move: -20deg}
        - {arm: psm1, servo_cp: ~}

  - name: no grasp candidate on the first image, nor under the thread at either height, away from crossings or not, ends the run without retrying it
    backend: {mock: mocks/no_camera.yaml}
    substitute:
      - match: reconstruct
        status: success
      - match: select_grasp
        status: failure
        reason: no safe grasp point
        code: no_candidate
      - match: under_the_thread
        status: failure
        reason: no safe grasp point
        code: no_candidate
      - match: under_the_thread_low
        status: failure
        reason: no safe grasp point
        code: no_candidate
      # (each rule replaces its node in both selections: away from crossings and not)
    expect:
      status: failure
      reason: no_candidate
      blackboard: {attempt: ~}
