# The lift ablation of docs/method.md §5 on the simulator: grasp the thread as in
# grasp_thread.yaml, then lift it on the arc about the needle end (`circular`, the main tree) or
# straight up along the tissue normal (`direct`, the paper's baseline), or not at all
# (`grasp_only`, the drag the grasp itself causes). The simulator's closing line reports how far
# the needle was dragged; the same scene and seed give the same grasp, so the difference is the
# lift's.
#
#   reel run trees/lift_ablation.yaml --scene scenes/easy-7.yaml --tree direct
#
# run: --scene scenes/easy-7.yaml
# expect: success
main: circular
trees:
  circular:
    sequence:
      - subtree: {tree: grasp, ports: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}}
      - circular_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}
      - jaw_holds: {name: still_holding, arm: "{arm}", code: slipped}
  direct:
    sequence:
      - subtree: {tree: grasp, ports: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}}
      - direct_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}
      - jaw_holds: {name: still_holding, arm: "{arm}", code: slipped}
  grasp_only:
    subtree: {tree: grasp, ports: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}}
  grasp:
    sequence:
      - parallel:
          name: enable
          children:
            - enable_arm: {arm: psm1}
            - enable_arm: {arm: psm2}
      - capture_stereo: {frame: "{frame}"}
      - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
      - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre_grasp}"}
      - closest_arm: {pose: "{grasp}", arm: "{arm}"}
      - open_jaw: {arm: "{arm}"}
      - move_arm: {name: to_pre_grasp, arm: "{arm}", goal: "{pre_grasp}"}
      - move_arm: {name: to_grasp, arm: "{arm}", goal: "{grasp}"}
      - close_jaw: {arm: "{arm}"}
      - jaw_holds: {name: grasped, arm: "{arm}"}
