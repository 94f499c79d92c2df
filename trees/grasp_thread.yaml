# Perceive and grasp the suture thread on the simulated dVRK, with recovery: every attempt
# re-images the scene, picks the grasp point (closest to the needle, away from the tissue,
# reliable, not steep), approaches from the pre-grasp point and closes the jaw; a missed or
# slipped grasp opens the jaw and backs off along the approach, to the pre-grasp point, before
# the next attempt.
#
# run: --scene scenes/easy-7.yaml
# expect: success
main: grasp_thread
trees:
  grasp_thread:
    sequence:
      name: root
      children:
        - parallel:
            name: enable
            children:
              - enable_arm: {arm: psm1}
              - enable_arm: {arm: psm2}
        - retry:
            name: attempts
            max_attempts: 3
            attempt: "{attempt}"
            child:
              subtree: {tree: grasp_once, ports: {arm: "{arm}", thread_length: "{thread_length}"}}
  grasp_once:
    sequence:
      name: grasp_once
      children:
        - set: {key: "{arm}", value: psm1}
        - capture_stereo: {frame: "{frame}"}
        - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", thread_length: "{thread_length}"}
        - select_grasp: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", grasp: "{grasp}", pre_grasp: "{pre_grasp}"}
        - closest_arm: {pose: "{grasp}", arm: "{arm}"}
        - open_jaw: {arm: "{arm}"}
        # The steps before the approach move nothing; once the arm sets off towards the thread,
        # a failure (or a halt) backs it off along the approach axis, to the pre-grasp point
        # (above the grasp, away from the tissue), wherever the attempt stopped.
        - try_catch:
            name: approach
            children:
              - move_arm: {name: to_pre_grasp, arm: "{arm}", goal: "{pre_grasp}"}
              - move_arm: {name: to_grasp, arm: "{arm}", goal: "{grasp}"}
              - close_jaw: {arm: "{arm}"}
              - jaw_holds: {name: grasped, arm: "{arm}"}
              - move_arm: {name: lift, arm: "{arm}", goal: "{pre_grasp}"}
              - jaw_holds: {name: still_holding, arm: "{arm}", code: slipped}
              - sequence:
                  name: release_and_back_off
                  children:
                    - open_jaw: {arm: "{arm}"}
                    - move_arm: {name: back_off, arm: "{arm}", goal: "{pre_grasp}"}
