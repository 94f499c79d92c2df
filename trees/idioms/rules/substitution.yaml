# Scripted stand-ins for the robot skills of substitution.yaml: the first grasp misses, the
# second holds. `match` takes a node name or a path pattern (`*` one segment, `**` any).
substitute:
  - match: "substitution/**/capture_stereo"
    status: success
  - match: "substitution/**/reconstruct"
    status: success
    after: 50ms
  - match: "substitution/**/select_grasp"
    status: success
  - match: to_grasp
    status: success
    after: 100ms
  - match: "substitution/**/close_jaw"
    status: success
  - match: grasped
    statuses: [failure, success]
  - match: release
    status: success
