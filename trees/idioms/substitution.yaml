# Idiom: testing a tree without a robot. Substitution rules (rules/substitution.yaml beside this
# file) replace matched nodes by scripted ones — a status per execution, after a given time —
# so the tree's logic (here: a grasp that fails once and is retried with cleanup) runs with no
# backend at all. The same rules work in Rust tests through `BuildOptions::substitutions`.
#
# run: --backend none --substitute trees/idioms/rules/substitution.yaml
# expect: success
main: substitution
trees:
  substitution:
    retry:
      max_attempts: 3
      attempt: "{attempt}"
      child:
        try_catch:
          children:
            - capture_stereo: {frame: "{frame}"}
            - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
            - select_grasp: {thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre_grasp}"}
            - move_arm: {name: to_grasp, arm: psm1, goal: "{grasp}"}
            - close_jaw: {arm: psm1}
            - jaw_holds: {name: grasped, arm: psm1}
            - open_jaw: {name: release, arm: psm1}
