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
  source: 300 confirmed dialogs, 1,316 slot observations (ccgdialog model fit)
  dialogs: 300
  smoothing: 1.0
  yes_no_accuracy:
    estimate: 0.9690721649484536
    low: 0.9267631692050123
    high: 0.9935085452301357
    count: 93
  slots:
    task:
      known:
        right:
          estimate: 0.9946091644204852
          low: 0.9850342055649928
          high: 0.9993447086586411
          count: 368
        wrong:
          estimate: 0.0026954177897574125
          low: 6.842416702554205e-05
          high: 0.009920409331746914
          count: 0
        unknown:
          estimate: 0.0026954177897574125
          low: 6.842416702554205e-05
          high: 0.009920409331746914
          count: 0
    item:
      known:
        right:
          estimate: 0.8861111111111111
          low: 0.8513773643106852
          high: 0.9167856885171412
          count: 318
        wrong:
          estimate: 0.03611111111111111
          low: 0.019419540465288255
          high: 0.05766043126815932
          count: 12
        unknown:
          estimate: 0.07777777777777778
          low: 0.052450386490593186
          high: 0.10754030305382292
          count: 27
      unknown:
        unknown:
          estimate: 0.9302325581395349
          low: 0.8680419660451648
          high: 0.973656069653473
          count: 79
        wrong:
          estimate: 0.06976744186046512
          low: 0.02634393034652706
          high: 0.13195803395483516
          count: 5
    recipient:
      known:
        right:
          estimate: 0.9351535836177475
          low: 0.9043238313863052
          high: 0.9603732632366564
          count: 273
        wrong:
          estimate: 0.05460750853242321
          low: 0.03164057041665393
          high: 0.08331226223370629
          count: 15
        unknown:
          estimate: 0.010238907849829351
          low: 0.0021237723015665455
          high: 0.02452171508439114
          count: 2
      unknown:
        unknown:
          estimate: 0.9516129032258065
          low: 0.9076843631171047
          high: 0.9818905878470316
          count: 117
        wrong:
          estimate: 0.04838709677419355
          low: 0.018109412152968355
          high: 0.0923156368828953
          count: 5
