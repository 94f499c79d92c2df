# A demo of the engine's recovery patterns (runs without a robot).
#
# run: --backend none
# expect: success
main: demo
blackboard:
  max_attempts: 3
trees:
  demo:
    sequence:
      name: root
      children:
        - log: {message: "starting the demo"}
        - retry:
            name: retry_until_third
            max_attempts: "{max_attempts}"
            delay: 100ms
            backoff: 2.0
            attempt: "{attempt}"
            child:
              fallback:
                - check: {name: third_attempt, key: "{attempt}", op: ">=", value: 3}
                - force_failure:
                    child:
                      wait: {name: try_and_fail, duration: 50ms}
        - fallback:
            - try_catch:
                name: work_with_cleanup
                children:
                  - timeout:
                      duration: 200ms
                      child:
                        wait: {name: too_slow, duration: 1s}
                  - wait: {name: cleanup, duration: 50ms}
            - log: {message: "the try block timed out; cleaned up and recovered"}
