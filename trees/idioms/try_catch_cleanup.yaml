# Idiom: try/catch cleanup on the simulated dVRK. The try block opens the jaw, approaches and
# closes it, then checks that it holds something; here it closes on nothing, so the check fails
# and the catch (the last child) runs: open the jaw and back off, so the arm is left safe. The
# catch also runs when the block is halted from above. `try_catch` then fails, and the fallback
# reports the miss.
#
# run: --scene scenes/default.yaml
# expect: success
main: try_catch_cleanup
trees:
  try_catch_cleanup:
    sequence:
      - enable_arm: {arm: psm1}
      - fallback:
          - try_catch:
              name: grasp_attempt
              children:
                - open_jaw: {arm: psm1}
                - move_arm_by: {name: approach, arm: psm1, offset: [0, 0, 5mm]}
                - close_jaw: {arm: psm1}
                - jaw_holds: {name: holds_something, arm: psm1}
                - sequence:
                    name: cleanup
                    children:
                      - open_jaw: {arm: psm1}
                      - move_arm_by: {name: back_off, arm: psm1, offset: [0, 0, -5mm]}
          - log: {message: "the grasp missed; the catch opened the jaw and backed off"}
