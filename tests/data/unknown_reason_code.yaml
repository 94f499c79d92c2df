# A recovery branch naming a reason code no skill gives (a typo): `reel check` refuses it.
trees:
  t:
    fallback:
      - failure_reason:
          code: "{why}"
          child: {jaw_holds: {arm: psm1, code: slipped}}
      - sequence:
          - reason_is: {code: "{why}", codes: [empty_grsp]}
          - open_jaw: {arm: psm1}
