# Idiom: the recovery node (Nav2's RecoveryNode). Run the task; when it fails, run the
# recovery, which changes the situation, then the task again — at most `retries` times. Unlike a
# plain retry, the second attempt does not repeat the first on an unchanged world: here the
# recovery clears the obstacle the task failed on.
#
# run: --backend none
# expect: success
main: recovery_node
blackboard:
  path_clear: false
trees:
  recovery_node:
    recovery:
      retries: 2
      children:
        - sequence:
            name: task
            children:
              - check: {name: path_is_clear, key: "{path_clear}", op: "==", value: true}
              - log: {message: "task done"}
        - sequence:
            name: clear_the_path
            children:
              - log: {message: "recovering: clearing the path before trying again"}
              - set: {key: "{path_clear}", value: true}
