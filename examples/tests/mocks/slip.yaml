# PSM1's jaw closes on the thread, which slips out 300 ms later; its moves take 250 ms.
arms:
  psm1:
    jaw: [{slip: 300ms}]
    then: {succeed: 250ms}
