# The grasp-selection nodes on the mock robot seeing the Easy scene (run by the test suite):
# select_grasp ranks the candidates, exclude_grasp rules the chosen point out, and next_grasp
# takes the next-best from the ranking without re-imaging, or fails with no_candidate when
# everything is excluded.
backend: {mock: mocks/easy-7.yaml}
cases:
  - name: next_grasp takes the best candidate outside the exclusions
    node:
      sequence:
        - capture_stereo: {frame: "{frame}"}
        - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
        - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", index: "{first}", arc_length: "{l}", ranked: "{ranked}", candidates: "{n}"}
        - exclude_grasp: {arc_length: "{l}", half_width: 1mm, point: "{grasp}", radius: 1mm, excluded: "{ex}"}
        - next_grasp: {ranked: "{ranked}", exclude: "{ex}", grasp: "{grasp2}", index: "{second}", arc_length: "{l2}"}
    expect:
      status: success
      blackboard: {first: 33, second: 36, n: 9, ranked: RankedGrasps, ex: GraspExclusions}

  - name: next_grasp fails with no_candidate when every candidate is excluded
    node:
      sequence:
        - capture_stereo: {frame: "{frame}"}
        - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
        - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", ranked: "{ranked}"}
        - exclude_grasp: {arc_length: 0, half_width: 1m, excluded: "{ex}"}
        - next_grasp: {ranked: "{ranked}", exclude: "{ex}", grasp: "{grasp2}"}
    expect:
      status: failure
      reason: no_candidate

  - name: a parameter out of range stops the run, naming the node and the value, not a fallback to the next selection
    node:
      fallback:
        - sequence:
            - capture_stereo: {frame: "{frame}"}
            - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
            - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", crossing_clearance: -1mm}
        - select_grasp: {name: fallback_selection, thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}"}
    expect:
      status: error
      reason: crossing_clearance_m = -0.001
      blackboard: {grasp: ~}
