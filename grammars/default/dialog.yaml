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
