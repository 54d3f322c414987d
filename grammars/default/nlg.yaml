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

# Answers that are not requests (dialog/agent.py, dialog/observe.py: recognised by their words).
# "help", "what can you do", "?": what the robot can do, then the pending question again. Here
# {task}, {item} and {recipient} are the lists of the tasks, items and people the robot knows.
help: "I can do these tasks: {task}. Items I know: {item}. People I know: {recipient}."
# "bye", "quit", "cancel", "never mind": the dialog ends with no report.
goodbye: "All right, I will not do anything. Goodbye!"
# "i don't know", "no idea", "whatever": said before the next question.
no_answer: "No problem."
# "i don't know" when asked for a new name: the robot goes on without learning it.
name_unknown: "No problem, let us go on without it."
# The same question right after "i don't know", asked another way.
reword_again: "Tell me in one sentence what you need, for example: bring coffee to alice."
ask_again:
  task: "What kind of task is it? Say help to hear what I can do."
  item: "Which item would you like me to bring? Say help to hear the items I know."
  recipient: "Which person is it for? Say help to hear the people I know."
confirm_again: "Please just say yes or no."
# A request for the person talking ("get me a coffee") when the robot does not know who that is.
who_are_you: "Who are you?"
