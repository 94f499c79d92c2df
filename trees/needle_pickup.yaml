# Needle pickup by reeling in the thread (docs/method.md §1–7) with recovery for the failures
# the skills can tell apart today; trees/needle_pickup_open_loop.yaml is the same pickup
# without recovery. Each branch changes the situation before trying again:
#
# - the jaw closed on nothing (`empty_grasp`), closed on tissue (`tissue_pinch`: the jaw stopped
#   wider than a thread stops it), or the thread slipped out during the lift or the lengthening
#   (`slipped`): open, back off, park both arms where they started (out of the view, so no tool
#   is taken for tissue or hides the thread), exclude that point and stretch of thread,
#   re-image (the release moved the thread) and take the best grasp outside the exclusions: a
#   different point, not the same one again;
# - the hanging thread off the plan's line (the thread leaving the cone): before each handoff
#   fishing looks again (`look`, the check `thread_in_cone` makes as a node) and closes on the
#   thread where it is, with the thread 7 mm inside the 9 mm jaws (`bite`), after bringing the
#   holder and the point under it into the camera's view (`into_view`: after lengthening the
#   holder is often above the image); each look also locates the needle, which decides when
#   the holder is within 10 mm of it;
# - a handoff missed the hanging thread (`handoff_missed`): the free gripper has reopened and
#   backed off, the holder still holds; fish on from the holder, 5 mm lower on the thread;
# - then, beyond the paper, the free jaw takes the needle on its body (`grasp_needle`,
#   docs/method.md §10): the free arm steps back out of the view, the holder shows the needle
#   to the camera with its wrist straight (the shaft up towards the arm, not in front of the
#   needle); a close on nothing (`empty_grasp`) opens, backs off and looks again (the close
#   moved the needle); the needle not found there (`needle_not_found`: fishing stopped on a
#   thread length that fell short of the needle) fishes on, looking before each handoff, and
#   takes it again.
#
# - no point whose depth bound k̄ is δs clear of the tissue (`no_candidate`): grasp under the
#   thread instead (tips δs above the tissue, below the thread as estimated: `capture_margin`),
#   and where the thread is lower than that too, with the tips 1.5 mm above the tissue
#   (`safety_margin_flat`); each first away from the thread's other strands
#   (`crossing_clearance`), then near them.
#
# Not answered yet: two strands caught (the `thread_in_jaw` check exists, not used here yet:
# docs/perception.md, "Thread in the jaw"), and a thread lying too flat even for the grasp
# under it with the tips 1.5 mm up (needs a skill that changes the scene, e.g. lifting the
# thread with the other tool); those failures end the run with their reason.
#
# run: --scene scenes/easy-7.yaml
# expect: success
# The settings the ablations of docs/trials.md change (`reel trials --ablate …`, or `--set`):
# δr and eq. 10's depth bound (reliability-aware selection), δs (pinch avoidance), the lift.
blackboard:
  min_reliability: 0.4
  use_depth_bound: true
  # Eq. 10 as the deepest point's height above the tissue along its normal, with δs 2 mm, not
  # the paper's depth comparison with the nearest tissue point at 1 mm (that point lies beside
  # the thread, up the slope on tissue tilted towards the camera: docs/method.md §3).
  height_along_normal: true
  safety_margin: 2mm
  # Where no point's depth bound is δs clear of the tissue, grasp under the thread: the tips δs
  # above the tissue, the thread as estimated at least this much above them (about the 95th
  # percentile of the thread's depth error, docs/perception.md). A thread within δs plus this
  # of the tissue everywhere is still `no_candidate`; `--set capture_margin=1m` turns the
  # grasp under the thread off.
  capture_margin: 1mm
  # Where even that finds nothing (the thread 2–3.5 mm above the tissue at its highest, as on
  # most Hard and Occlusion scenes that ended `no_candidate`), grasp under the thread with the
  # tips this near the tissue, still with the open jaw's footprint clear of it. 1.5 mm, not the
  # paper's 1 mm: at 1 mm two trials of 100 pinched (0.4 mm of tissue between the blades, the
  # arm's calibration error plus the tissue estimate's), at 1.5 mm none of 200 did; pickups
  # 44 → 49 and 48 → 50 (docs/trials.md).
  safety_margin_flat: 1.5mm
  # Beyond the paper: the grasp point is first looked for away from the other strands of the
  # thread, none within this distance across the tissue normal (a crossing, a strand
  # alongside), where the closing jaw takes the other strand or both; only where none is left
  # near them (docs/method.md §3, "Crossings").
  crossing_clearance: 4mm
  lift: circular
  # The jaw opens 30° for the grasp, not 60°: every pinch of a grasp in the simulator was at an
  # open blade tip's corner, 4.5 mm aside at 60° (2.3 mm at 30°, still wider than where the
  # thread can be). Over 200 trials (seeds 0–24 and 100–124) it gave 165 pinch-free against
  # 154 and 42 pickups against 38 (docs/trials.md).
  grasp_opening: 30deg
  # The gripper approaches the grasp along the tissue normal (`approach: normal`: the blades
  # open parallel to the tissue), not in eq. 13's frame from the view ray, whose opening axis
  # leaned 2–34° (median 17°) out of the tissue's plane on twelve grasps that pinched, so one
  # open blade's tip corner was up to 1.3 mm lower than the thread (docs/trials.md).
  approach: normal
  # Fishing stops when the holder is within `reach` of the needle as last seen (the paper's
  # 10 mm). 7 mm, a margin for the located swage's error, gives about 4 more pickups of 100,
  # but where the thread left by the estimate runs out first (over ROS on easy-7, the needle as
  # seen still 7–10 mm away) the run then ends `needle_not_reached` (docs/trials.md).
  reach: 10mm
  # The free gripper's tips go this far past the hanging thread at a handoff, so the thread lies
  # deep in the 9 mm jaws (a closing jaw squeezes a thread at its tips out): against 3 mm,
  # pickups 52 → 61 and 54 → 61, tree successes 41 → 51 and 46 → 52 (docs/method.md §7).
  handoff_bite: 7mm
  # fishing looks at the hanging thread and the needle before each handoff (`--set look=false`:
  # the plan alone, as on a mock whose camera shows the scene as it started)
  look: true
  # After the pickup, the free jaw takes the needle on its body (docs/method.md §10).
  grasp_needle: true
  # How much more thread fishing reels in, at most, when the needle is not at the holder after
  # the first fishing (the `fish_on` branch).
  fish_on: 60mm
main: needle_pickup
trees:
  needle_pickup:
    sequence:
      name: root
      children:
        - parallel:
            name: enable
            children:
              - enable_arm: {arm: psm1}
              - enable_arm: {arm: psm2}
        # Where the arms start, out of the camera's way: they go back there before re-imaging,
        # so that no tool in the view is taken for tissue or hides the thread.
        - arm_pose: {name: psm1_start, arm: psm1, pose: "{psm1_park}"}
        - arm_pose: {name: psm2_start, arm: psm2, pose: "{psm2_park}"}
        # Perceive once; no candidate on this image ends the run (re-imaging an unchanged
        # scene would give the same answer).
        - subtree: {name: perceive, tree: perceive, ports: {arm: "{arm}", frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", thread_length: "{thread_length}", grasp_index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", safety_margin_flat: "{safety_margin_flat}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", crossing_clearance: "{crossing_clearance}", grasp_opening: "{grasp_opening}"}}
        - retry:
            name: grasp_attempts
            max_attempts: 3
            attempt: "{attempt}"
            child:
              sequence:
                name: attempt
                children:
                  # After a failed attempt: re-image, and select outside the exclusions.
                  - fallback:
                      - check: {key: "{attempt}", value: 1}
                      - subtree: {name: re_perceive, tree: perceive, ports: {arm: "{arm}", frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", thread_length: "{thread_length}", grasp_index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", safety_margin_flat: "{safety_margin_flat}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", crossing_clearance: "{crossing_clearance}", grasp_opening: "{grasp_opening}"}}
                  - subtree: {tree: grasp_and_lift, ports: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", thread_length: "{thread_length}", lift: "{lift}", grasp_opening: "{grasp_opening}", psm1_park: "{psm1_park}", psm2_park: "{psm2_park}"}}
        - subtree:
            name: fish
            tree: fish
            ports: {arm: "{arm}", tissue: "{tissue}", thread_length: "{thread_length}", holder: "{holder}", needle_distance: "{needle_distance}", cone_escapes: "{cone_escapes}", look: "{look}", reach: "{reach}", bite: "{handoff_bite}"}
        - log: {message: "needle reached: the holder's distance to the needle as last seen (or the thread left, when shorter at the end)", value: "{needle_distance}"}
        # Beyond the paper: take the needle itself in the free jaw (`--set grasp_needle=false`
        # ends at the paper's pickup, the holder within reach of the needle).
        - fallback:
            - check: {key: "{grasp_needle}", value: false}
            - failure_reason:
                code: "{needle_why}"
                child:
                  subtree: {name: grasp_needle, tree: grasp_needle, ports: {holder: "{holder}", tissue: "{tissue}", arc_from_swage: "{needle_arc}", psm1_park: "{psm1_park}", psm2_park: "{psm2_park}"}}
            # The needle not at the holder (`needle_not_found`): fishing stopped on the thread's
            # bookkeeping where no look located the needle, and that thread was short of it
            # (the reconstruction's needle end was not the needle: the thread ran out of the
            # view or under the gauze). Fish on — looking before each handoff, so it stops as
            # soon as the needle is seen within reach — and take the needle again, only if at
            # least one handoff reeled thread in (otherwise the same view of the same scene).
            - sequence:
                name: fish_on
                children:
                  - reason_is: {code: "{needle_why}", codes: [needle_not_found]}
                  - fishing: {name: fishing_on, arm: "{holder}", tissue: "{tissue}", thread_length: "{fish_on}", h_workspace: 60mm, reach: "{reach}", look: "{look}", into_view: true, bite: "{handoff_bite}", cone_escapes: "{cone_escapes_on}", holder: "{holder}", needle_distance: "{needle_distance}", steps: "{steps_on}"}
                  - inverter:
                      child:
                        check: {key: "{steps_on}", value: 0}
                  - subtree: {name: grasp_needle_again, tree: grasp_needle, ports: {holder: "{holder}", tissue: "{tissue}", arc_from_swage: "{needle_arc}", psm1_park: "{psm1_park}", psm2_park: "{psm2_park}"}}

  # The thread and tissue from a fresh stereo pair, the best grasp outside the exclusions and
  # the arm that reaches it.
  perceive:
    sequence:
      name: perceive
      children:
        - capture_stereo: {frame: "{frame}"}
        - reconstruct: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}"}
        - fallback:
            name: grasp_point
            children:
              - subtree: {name: away_from_crossings, tree: grasp_point, ports: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", thread_length: "{thread_length}", grasp_index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", safety_margin_flat: "{safety_margin_flat}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", grasp_opening: "{grasp_opening}", crossing_clearance: "{crossing_clearance}"}}
              # Where every candidate is near another strand (often the only points high
              # enough are where one strand lies over another): the same, crossings allowed.
              - subtree: {name: crossings_allowed, tree: grasp_point, ports: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", thread_length: "{thread_length}", grasp_index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", safety_margin_flat: "{safety_margin_flat}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", grasp_opening: "{grasp_opening}", crossing_clearance: 0mm}}
        - closest_arm: {pose: "{grasp}", arm: "{arm}"}

  # The best grasp outside the exclusions, at three heights in turn (docs/method.md §3): by the
  # depth bound, under the thread, under it with the tips lower; none with another strand of
  # the thread within `crossing_clearance` (0: anywhere).
  grasp_point:
    fallback:
      name: grasp_point
      children:
        - select_grasp: {frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", arc_length: "{thread_length}", index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", height_along_normal: "{height_along_normal}", approach: "{approach}", crossing_clearance: "{crossing_clearance}"}
        # No point whose depth bound is δs clear of the tissue (the thread lies within a
        # few millimetres of it): grasp under the thread instead, the tips δs above the
        # tissue and below the thread as estimated, where that is `capture_margin` higher
        # (docs/method.md §3, "Grasping under the thread"); the open blades must clear
        # the tissue too. A thread lower than estimated is missed (an empty grasp, which
        # the attempts answer), not pinched with the tissue.
        - select_grasp: {name: under_the_thread, frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", arc_length: "{thread_length}", index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", crossing_clearance: "{crossing_clearance}", jaw_margin: 0mm, open_angle: "{grasp_opening}"}
        # The thread lower still: the same with the tips `safety_margin_flat` above the
        # tissue.
        - select_grasp: {name: under_the_thread_low, frame: "{frame}", thread: "{thread}", tissue: "{tissue}", exclude: "{exclude}", grasp: "{grasp}", pre_grasp: "{pre_grasp}", arc_length: "{thread_length}", index: "{grasp_index}", min_reliability: "{min_reliability}", use_depth_bound: "{use_depth_bound}", safety_margin: "{safety_margin_flat}", height_along_normal: "{height_along_normal}", approach: "{approach}", capture_margin: "{capture_margin}", crossing_clearance: "{crossing_clearance}", jaw_margin: 0mm, open_angle: "{grasp_opening}"}

  # Grasp, lift on the arc, lengthen. A grasp that holds nothing (now or after the lift) is
  # released and its point (1 mm about it, along the thread and in space) excluded before the
  # attempt fails. The exclusion is small: safe candidates often lie in one short stretch (on
  # the Easy scene, the top of the phantom), and the next-best one a millimetre or two away
  # is a different grasp.
  grasp_and_lift:
    fallback:
      name: grasp_and_lift
      children:
        - failure_reason:
            code: "{why}"
            child:
              sequence:
                name: grasp_lift_lengthen
                children:
                  - open_jaw: {arm: "{arm}", angle: "{grasp_opening}"}
                  - move_arm: {name: to_pre_grasp, arm: "{arm}", goal: "{pre_grasp}"}
                  - move_arm: {name: to_grasp, arm: "{arm}", goal: "{grasp}"}
                  - close_jaw: {arm: "{arm}"}
                  - jaw_holds: {name: grasped, arm: "{arm}", max_angle: 6deg}
                  - if_then_else:
                      name: lift
                      children:
                        - check: {key: "{lift}", value: direct}
                        - direct_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}
                        - circular_lift: {arm: "{arm}", thread: "{thread}", tissue: "{tissue}"}
                  - jaw_holds: {name: still_holding, arm: "{arm}", code: slipped}
                  - lengthen: {arm: "{arm}", tissue: "{tissue}", distance: 40mm, h_workspace: 60mm}
                  - jaw_holds: {name: held_after_lengthen, arm: "{arm}", code: slipped}
        - force_failure:
            child:
              sequence:
                name: release_and_exclude
                children:
                  - reason_is: {code: "{why}", codes: [empty_grasp, slipped, tissue_pinch]}
                  - open_jaw: {arm: "{arm}"}
                  - move_arm_by: {name: back_off, arm: "{arm}", offset: [0, 0, -15mm]}
                  - parallel:
                      name: park
                      children:
                        - move_arm: {arm: psm1, goal: "{psm1_park}"}
                        - move_arm: {arm: psm2, goal: "{psm2_park}"}
                  - exclude_grasp: {exclude: "{exclude}", arc_length: "{thread_length}", half_width: 1mm, point: "{grasp}", radius: 1mm, excluded: "{exclude}"}

  # Algorithm 2; after a missed handoff, fish on from the holder 5 mm lower on the thread.
  fish:
    sequence:
      name: fish
      children:
        # before the first handoff the grasping arm holds all of thread_length
        - set: {key: "{holder}", value: "{arm}"}
        - set: {key: "{needle_distance}", value: "{thread_length}"}
        - fallback:
            - failure_reason:
                code: "{why}"
                child:
                  fishing: {arm: "{arm}", tissue: "{tissue}", thread_length: "{thread_length}", h_workspace: 60mm, reach: "{reach}", look: "{look}", into_view: true, bite: "{bite}", cone_escapes: "{cone_escapes}", holder: "{holder}", needle_distance: "{needle_distance}"}
            - sequence:
                name: re_approach_lower
                children:
                  - reason_is: {code: "{why}", codes: [handoff_missed]}
                  - fishing: {name: fishing_lower, arm: "{holder}", tissue: "{tissue}", thread_length: "{needle_distance}", h_workspace: 60mm, reach: "{reach}", look: "{look}", into_view: true, bite: "{bite}", lower: 5mm, cone_escapes: "{cone_escapes_lower}", holder: "{holder}", needle_distance: "{needle_distance}"}

  # The needle in the free jaw (docs/method.md §10, "Grasping the needle"): on its body, 0.4 of
  # the arc from the swage, its plane perpendicular to the jaw, as a needle driver holds it for
  # a throw. Each attempt looks again — the needle hangs from the thread and swings, and a jaw
  # that closed on nothing has pushed it — so a second attempt aims where the needle is now,
  # not where the first one missed it. A needle too near the tissue to take without pinching
  # it (`needle_on_tissue`) or not found ends the attempt before any arm moves.
  grasp_needle:
    retry:
      name: needle_attempts
      max_attempts: 2
      attempt: "{needle_attempt}"
      child:
        sequence:
          name: needle_attempt
          children:
            # Again only after a jaw that closed on nothing: the needle moved. Not found or too
            # near the tissue, it would be seen the same again.
            - fallback:
                - check: {key: "{needle_attempt}", value: 1}
                - reason_is: {code: "{why}", codes: [empty_grasp]}
            - other_arm: {arm: "{holder}", other: "{free}"}
            - failure_reason:
                code: "{why}"
                child:
                  sequence:
                    name: look_at_the_needle
                    children:
                      # the free arm steps back to where it started: after fishing it is
                      # beside the holder, and its jaw (open after letting the thread go)
                      # hides the needle from one view or both
                      - fallback:
                          name: free_arm_aside
                          children:
                            - sequence: {children: [{check: {key: "{free}", value: psm1}}, {move_arm: {arm: psm1, goal: "{psm1_park}"}}]}
                            - sequence: {children: [{check: {key: "{free}", value: psm2}}, {move_arm: {arm: psm2, goal: "{psm2_park}"}}]}
                      # the holder shows the needle to the camera: its tips on the optical
                      # axis 45 mm above the tissue (after fishing they are at the top of the
                      # workspace, often out of the view); the needle hangs below them
                      - view_pose: {arm: "{holder}", tissue: "{tissue}", height: 45mm, straighten_wrist: true, pose: "{holder_tips}"}
                      - move_arm: {name: show_the_needle, arm: "{holder}", goal: "{holder_tips}"}
                      # the needle swings after the move: looked at once it hangs still
                      - wait: {name: needle_settles, duration: 2s}
                      # looked for near the holder's tips, not the thread's end (a few
                      # millimetres of thread, half in the jaw)
                      - capture_stereo: {frame: "{needle_frame}"}
                      - locate_needle: {frame: "{needle_frame}", near: "{holder_tips}", needle: "{needle}"}
                      - needle_grasp: {needle: "{needle}", arm: "{free}", tissue: "{tissue}", fraction: 0.4, bite: 3mm, open_angle: 40deg, via: "{needle_via}", grasp: "{needle_grasp}", pre_grasp: "{needle_pre_grasp}", arc_from_swage: "{arc_from_swage}"}
            - fallback:
                - failure_reason:
                    code: "{why}"
                    child:
                      sequence:
                        name: take_the_needle
                        children:
                          - open_jaw: {arm: "{free}", angle: 40deg}
                          # turn to the grasp's orientation 20 mm above the pre-grasp, the
                          # shaft clear of the tissue, then down to it and in
                          - move_arm: {name: above_the_needle, arm: "{free}", goal: "{needle_via}"}
                          - move_arm: {name: to_needle_pre_grasp, arm: "{free}", goal: "{needle_pre_grasp}"}
                          - move_arm: {name: to_needle, arm: "{free}", goal: "{needle_grasp}"}
                          - close_jaw: {arm: "{free}", measured: "{needle_jaw_angle}"}
                          # a 0.8 mm wire 6 mm from the pivot stops a real jaw near 8°, a 0.3 mm
                          # thread near 3°, nothing at the closed angle; the simulator's jaw stops
                          # where it first clamps (6–7° on the wire and on thread alike), so there
                          # this tells a jaw that closed on nothing, not what it holds (the trials
                          # score that from ground truth)
                          - jaw_holds: {name: needle_held, arm: "{free}", min_angle: 4deg}
                # a jaw that closed on nothing opens and backs off before the next look
                - force_failure:
                    child:
                      sequence:
                        name: release_and_back_off
                        children:
                          - reason_is: {code: "{why}", codes: [empty_grasp]}
                          - open_jaw: {arm: "{free}", angle: 40deg}
                          - move_arm: {name: back_to_needle_pre_grasp, arm: "{free}", goal: "{needle_pre_grasp}"}
