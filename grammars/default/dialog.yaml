# Parameters of the dialog-track and knowledge-track POMDPs (dialog/model.py).
#
# Override them per robot in WORKSPACE/dialog.yaml (same layout; only the keys
# you change) or from Python with build_dialog_model(requests, {"discount": 0.95}).
# Other sections of this file belong to other parts of ccgdialog; the models
# read only the "pomdp" section.

pomdp:
  # Discount factor of both POMDPs.
  discount: 0.99

  # Rewards (paper section III-A): r^C for a confirming question, r^W for a
  # wh-question, r^+ for reporting the true request, r^- for a wrong report.
  reward_confirm: -1.0
  reward_wh: -1.5
  reward_correct_report: 30.0
  reward_wrong_report: -30.0

  # P(yes | the confirmed value is the true one) = P(no | it is not).
  yes_no_accuracy: 0.8

  # Accuracy of a wh-answer about a slot with n values (paper: 0.8 for a
  # known word in a small domain, falling as the domain grows):
  #   p(n) = min(wh_accuracy, max(wh_accuracy_min,
  #              wh_accuracy - wh_accuracy_decay * (n - wh_reference_size)))
  # i.e. 0.80 up to 4 values, then 0.02 less per extra value, never below 0.5.
  # A wrong answer is one of the slot's other n - 1 values, uniformly.
  wh_accuracy: 0.8
  wh_reference_size: 4
  wh_accuracy_decay: 0.02
  wh_accuracy_min: 0.5

  # Asking for a slot the true request does not have (the item of a navigation
  # or guidance request): the answer is "none" with this probability, otherwise
  # a uniformly random value of the slot.
  none_when_absent: 0.8

  # Knowledge track: P(unknown-entity observation | the true entity is unknown)
  # for a wh-question. null: the same p(n) as a known value, n counting the
  # unknown entity as one more value of the slot. Otherwise the answer is a
  # uniformly random known value.
  unknown_accuracy: null

  # The authors' public simulator's wh-answer accuracy p(n) = 1 / n^e instead
  # of the linear formula above (e = 0.3 there: 0.62 at 5 values, 0.58 at 6).
  # null: the linear formula.
  wh_accuracy_exponent: null

  # Knowledge track: P(yes) to "is it X?" for a known X when the true entity is
  # the unknown one. null: 1 - yes_no_accuracy, as for any other wrong value;
  # the authors' public simulator uses 0 (a known value is never confirmed for
  # an unknown entity).
  confirm_yes_when_unknown: null


# The observation noise fitted from 300 simulated chats with the shipped domain (typos, unknown names):
#   python benchmarks/fit_shipped_model.py --dialogs 300 --seed 0 --out DIR
# then this section is DIR's fit (ccgdialog model fit DIR/transcripts --workspace grammars/default).
# The chat agent uses it (agent.yaml noise_model: fitted); `ccgdialog model fit --workspace W` on a
# study's transcripts writes a workspace's own, which takes precedence.
fitted:
  source: 300 confirmed dialogs, 1,108 slot observations (ccgdialog model fit)
  dialogs: 300
  smoothing: 1.0
  yes_no_accuracy:
    estimate: 0.9183673469387755
    low: 0.856951544231931
    high: 0.9637197501798367
    count: 89
  slots:
    task:
      known:
        right:
          estimate: 0.9939759036144579
          low: 0.9832830254270695
          high: 0.9992674104473208
          count: 329
        wrong:
          estimate: 0.0030120481927710845
          low: 7.648592067679817e-05
          high: 0.011082779355683763
          count: 0
        unknown:
          estimate: 0.0030120481927710845
          low: 7.648592067679817e-05
          high: 0.011082779355683763
          count: 0
    item:
      known:
        right:
          estimate: 0.95
          low: 0.9204664267068838
          high: 0.973007032887565
          count: 246
        wrong:
          estimate: 0.038461538461538464
          low: 0.018667674872453355
          high: 0.06493737832025405
          count: 9
        unknown:
          estimate: 0.011538461538461539
          low: 0.0023950950023359824
          high: 0.02761460762617643
          count: 2
      unknown:
        unknown:
          estimate: 0.9340659340659341
          low: 0.8750973340709829
          high: 0.9751433337209651
          count: 84
        wrong:
          estimate: 0.06593406593406594
          low: 0.02485666627903497
          high: 0.12490266592901712
          count: 5
    recipient:
      known:
        right:
          estimate: 0.9431818181818182
          low: 0.9122979858959724
          high: 0.9677305371982333
          count: 248
        wrong:
          estimate: 0.05303030303030303
          low: 0.029404473995721547
          high: 0.08304308177130482
          count: 13
        unknown:
          estimate: 0.003787878787878788
          low: 9.62607962302715e-05
          high: 0.013928249364834654
          count: 0
      unknown:
        unknown:
          estimate: 0.9358974358974359
          low: 0.872301396247797
          high: 0.9785813316405674
          count: 72
        wrong:
          estimate: 0.0641025641025641
          low: 0.021418668359432614
          high: 0.127698603752203
          count: 4
