# Parameters of the dialog agent (dialog/agent.py) and its Algorithm 1 manager
# (dialog/manager.py). Override per robot in WORKSPACE/agent.yaml (same layout,
# only the keys you change) or from Python: Agent(workspace, params={...}).

agent:
  # Counted solving (the default): the solver stops after this many search trials, so the
  # same workspace, seed and answers give the same policy, and so the same dialog, on every
  # run and machine. The time limits below are then only safety caps; a solve stopped by one
  # says so (in the progress line and the transcript notes) since its policy may differ on
  # another machine. On the default domain (64 states) 8 trials give the lower bound a 5 s
  # timed solve reached (11.1 at the start belief) in about 9 s on one core; a policy is solved
  # once per KB and then read from WORKSPACE/policies/. null: timed solving (solve_seconds).
  solve_iterations: 8
  # Trials of the re-solve after an augmentation (warm-started from the old policy), while the
  # person waits mid-dialog: on the default domain 2 trials take about 2.5 s, 8 about 10 s;
  # the one-step lookahead (manager: lookahead) guards the shorter solve's choices.
  # null: the same as solve_iterations.
  augment_solve_iterations: 2
  # Seconds: with solve_iterations the safety cap of the first solve of a workspace (or after
  # the KB changed outside a dialog); without, the time the solver may spend.
  solve_seconds: 120.0
  # Seconds: the cap (or budget, when timed) of the re-solve after an augmentation.
  augment_solve_seconds: 60.0
  # Seconds for solving the knowledge-track POMDP (at start on a cache miss, and after each
  # augmentation). Algorithm 1 never acts on it, so it does not change a dialog; its policy is
  # cached in WORKSPACE/policies/ beside the dialog track's. 0: do not solve it.
  knowledge_solve_seconds: 0.3
  # "solve": the dialog POMDP's policy (cached per model). "summary": planned in a small summary
  # space (per slot: how sure the top value is, and whether a second competes), solved once per
  # slot-size bucket and kept in WORKSPACE/policies/; both tracks are then implicit models, so a
  # building of 50 items x 200 people (10,000 requests) starts in seconds (docs/scale.md).
  # "report": no solving; alpha vectors of the reports only, acted on by the one-step lookahead.
  # "auto": "solve" up to 100 requests (a 10 x 10 domain), "summary" above.
  policy: auto
  # After the robot learns a name under the "solve" policy, answer at once with the previous
  # policy mapped onto the new states (dialog/ready.py) and re-solve in a background thread; the
  # solved policy takes over at the start of a later turn (and goes to WORKSPACE/policies/ as
  # before). Which turn that is depends on the machine's speed, so a dialog that goes on after
  # learning a name can differ between runs. false: re-solve before answering (the person waits
  # seconds), the same dialog on every run; experiments and simulations turn it off.
  background_solve: true
  # After the report the robot asks "Is that right?": yes ends the dialog and only then are
  # its words, its pair and the entities it added kept; no reopens the dialog. false: the
  # report ends the dialog, and what it taught is kept only when every slot's value was
  # confirmed with a yes during the dialog (otherwise the entities it added are removed again).
  confirm_report: true
  # The dialog ends with a clear "I could not work out your request" after this many turns.
  max_turns: 30
  # Longer input is cut to this many characters before parsing (and the transcript says so).
  max_input_chars: 400
  # A new name has at most this many words.
  max_name_words: 3
  # After this many unusable names in a row the robot stops asking and goes on without adding.
  max_name_attempts: 3
  # Readings considered per answer.
  n_best: 5
  # A wh-question about a slot whose most likely value holds at least this much of the belief
  # names it ("Should I bring the coke, or another item?", nlg.yaml ask_heard); above 1: never.
  ask_heard_min: 0.5
  # How much more a typed answer read in full (no typo corrected, no word skipped) is trusted than
  # the model's observation accuracy says (which is set for noisy speech): the weight w of the
  # tempered update b'(s) ∝ b(s)·O(s,a,z)^w. 1: the model as it is; weaker evidence keeps 0.5.
  typed_weight: 2.0
  # The observation noise of both POMDPs: "fitted" (the fitted section of dialog.yaml, measured on
  # simulated people who mistype and mishear more than typing does, so typed_weight still applies)
  # or "tuned" (the pomdp section's guessed numbers). chat --profile overrides it.
  noise_model: fitted
  # Write a JSON-lines transcript of every dialog to WORKSPACE/transcripts/.
  transcript: true
  # After a dialog that ends with a confirmed report, store (first request, its meaning) in
  # WORKSPACE/pairs/ and align its unread words at once (lexicon learning, docs/learning.md):
  # a new statement is tentative until a second dialog aligns it the same way.
  learn_words: true
  # When a confirmed dialog taught a new tentative statement, ask once at the end "I did not
  # know 'scoot'. Does it mean go?": yes keeps it at once, no refuses it for good, anything
  # else leaves it tentative. The dialog's request is decided before; the answer never changes it.
  ask_new_words: true
  # Words stripped from the start of a name answer ("his name is Nate" -> "Nate"), longest first.
  name_fillers:
    - "oh"
    - "ok"
    - "okay"
    - "oh ok"
    - "well"
    - "so"
    - "sure"
    - "yes"
    - "yeah"
    - "his name is"
    - "her name is"
    - "their name is"
    - "its name is"
    - "the name is"
    - "the person is"
    - "the item is"
    - "it is called"
    - "they are called"
    - "he is called"
    - "she is called"
    - "name is"
    - "my name is"
    - "i mean"
    - "i said"
    - "it is"
    - "it's"
    - "its"
    - "he's"
    - "hes"
    - "she's"
    - "shes"
    - "they're"
    - "theyre"
    - "that's"
    - "thats"
    - "this is"
    - "that is"
    - "he is"
    - "she is"
    - "they are"
    - "call him"
    - "call her"
    - "call them"
    - "called"
    - "please"
    - "a"
    - "an"
    - "the"
  # Words stripped from the end of a name answer.
  name_trailers:
    - "please"
    - "thanks"
    - "thank you"
    - "i think"
    - "i guess"
    - "i believe"
    - "maybe"
    - "probably"

# Algorithm 1 (dialog/manager.py ManagerParams). null = the paper's formula.
manager:
  tau_b: null            # τ_b(|KB|) = 1/(1+e^(−⌊√|KB|⌋)) − 1/⌊√|KB|⌋
  ef_threshold: null     # Δ(|KB|) = max(0, ⌊√|KB|⌋)
  entropy_threshold: null  # h = 0.40358·|items| + 0.771449 (the authors' code)
  # Not in the paper: h is at most this share of ln(requests), so a building of 50 items still asks
  # for the whole request when nothing is known (the linear formula would give 21 nats there, more
  # than any belief's entropy). 0.9 is above the formula's share at the paper's sizes. null: no cap.
  entropy_cap: 0.9
  kb_size: null          # |KB| = dialog-track states (requests + terminal)
  update_plus_on_wh: false
  # Not in the paper: an answer whose name the parser does not know is, for b+, the
  # unknown-entity observation of the slot it left open (the dialog track still gets
  # the paper's random observation). Off = the paper's Algorithm 1 exactly.
  update_plus_on_unknown: true
  # Not in the paper: a word the robot does not know that an answer's reading places in a slot
  # ("bring a coffee to nate": the reading waits for the recipient where "nate" is) makes the robot
  # ask that name at once, at any KB size. The marginal test alone stops doing so from about 19
  # people on: one such answer lifts b+'s unknown marginal to a share that falls with the number of
  # people, while tau_b rises towards 1 with the KB. A known name given at the name prompt is the
  # slot's answer, so the question costs no more than the wh-question asked otherwise.
  name_placed: true
  # What b becomes after an augmentation: "plus" (the paper: the mapped b+, which has
  # not heard the wh-answers) or "combined" (b's distribution of the other slots times
  # b+'s distribution of the new one), so "coffee" need not be asked again.
  # "evidence" (ours): b is rebuilt on the grown KB from the dialog's real evidence (the parsed
  # answers, the unknown word read as the learned name), so no random observation outlives an
  # augmentation.
  augment_belief: evidence
  # Not in the paper: before a report, the dual track looks at b+ once more and adds an entity
  # when b+ gives the request less than one half (the knowledge track doubts what the dialog track
  # is sure of: the unknown name misheard as a known one). On in the tuned and fitted experiment
  # profiles (simulated users); off in chat, where the person confirms every report ("Is that
  # right?") and b+'s doubt after corrections and weak readings asked for names nobody had said.
  report_check: false
  # A value heard only through a random observation is confirmed before it is reported.
  confirm_random: true
  plus_reset_mix: 0.1
  # Not in the paper: pick among pi(b), each slot's wh-question and top confirmation and the
  # top report by a one-step lookahead on the policy's values (guards against early reports).
  lookahead: true
  ef_atol: 1.0e-9
  # Not in the paper (0 there): in every update of b and b+ the likelihood O(z|s,a) of a request is
  # at least this. The exact model calls some answers impossible for a request ("none" to "What
  # item should I bring?" for every delivery, heard when "take me to him" was read as a guidance),
  # and a request at probability 0 never comes back, whatever the person says after. 0.001 is
  # below every likelihood the guessed and the fitted models give (the least: the fitted 0.0030/2
  # for a wrong task, and 0.0038 for an unknown word when the person is known, which a higher floor
  # would blunt — it is what lets a first mention of a new name be strong evidence), so only the
  # impossible answers change; the mix below is what brings a request back after any history.
  likelihood_floor: 0.001
  # Not in the paper (0 there): after every update of b, b := (1 - e)·b + e·uniform. The floor
  # above cannot bound a long run of wrong answers (their odds multiply), this does: no request
  # falls below e/|requests| = 0.001/63 = 1.6e-5, and three plain typed answers naming the whole
  # request multiply its odds against any other by at least (0.8/0.1)^(2·3) = 262,144 (the task
  # is the least accurate slot: 0.8 right, 0.1 for each other task), so 1.6e-5 · 262,144 = 4.2 > 1:
  # after any answers, three consistent ones make the request the most likely (up to 262 requests).
  # The least belief it leaves a request costs nothing a report needs (the top can still hold 0.999).
  belief_mix: 0.001
