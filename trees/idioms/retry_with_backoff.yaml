# Idiom: retry with back-off. A step that may fail is tried again after a pause that grows by
# `backoff` each time (100 ms, 200 ms, then capped at 300 ms), at most `max_attempts` times. The
# attempt number (1, 2, …) is written to `{attempt}` before each attempt, so the child can
# change what it does on a later attempt (here it succeeds from the third one).
#
# run: --backend none
# expect: success
main: retry_with_backoff
trees:
  retry_with_backoff:
    retry:
      max_attempts: 4
      delay: 100ms
      backoff: 2.0
      max_delay: 300ms
      attempt: "{attempt}"
      child:
        sequence:
          - log: {message: "attempt", value: "{attempt}"}
          - check: {name: succeeds_from_the_third, key: "{attempt}", op: ">=", value: 3}
