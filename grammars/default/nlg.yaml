# What the robot says (dialog/nlg.py). Override per robot in WORKSPACE/nlg.yaml
# (same layout; only the keys you change).
#
# Placeholders: {item}, {recipient}, {task} are replaced by the surface names
# the KB keeps for the entities (kb: name(nate, "Nate")), falling back to the
# ASP identifier. {kind_noun} is "person" or "item".

# The first request of a dialog (Algorithm 1's reword branch at the uniform belief).
opening: "How can I help you?"
# Algorithm 1: H(b) > h later in the dialog.
reword: "Please reword your service request."

# Wh-questions, one per slot.
ask:
  task: "What can I do for you: a delivery or a guidance?"
  item: "What item should I bring?"
  recipient: "Who should I bring the item to?"

# Confirming questions, per slot; a per-task variant for the recipient.
confirm:
  task: "Do you want a {task}?"
  item: "Do you want me to deliver {item}?"
  recipient: "Is this {task} for {recipient}?"
  recipient_guidance: "Should I take you to {recipient}?"

# Knowledge augmentation: ask the name of the entity the robot does not know.
augment:
  recipient: "It seems I do not know the person you are talking about. Please write their name so I can learn it."
  item: "It seems I do not know the item you are talking about. Please write its name so I can learn it."
# After the name was learned (followed by the next question).
learned: "Thank you, now I know {name}."
# The name the user gave could not be used; the robot asks again.
bad_name: "Sorry, I could not use that as a name. Please write only the name, in letters (at most {max_words} words)."
# The "new" name is one the robot already knows.
known_name: "I already know {name}."

# Reports, per task: the end of the dialog.
report:
  delivery: "I will bring {item} to {recipient}."
  guidance: "I will take you to {recipient}."
  default: "I will do the {task} task for {recipient}."

# The turn cap was reached without a report.
give_up: "I am sorry, I could not work out your request in {turns} turns. Let us stop here."
