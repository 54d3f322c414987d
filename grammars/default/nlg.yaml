# What the robot says (dialog/nlg.py). Override per robot in WORKSPACE/nlg.yaml
# (same layout; only the keys you change).
#
# Placeholders: {item}, {recipient}, {task} are replaced by the surface names
# the KB keeps for the entities (kb: name(nate, "Nate")), falling back to the
# ASP identifier; {destination} is the same as {recipient} (the request's third
# slot: a person or a room). {kind_noun} is "person" or "item". {tasks} lists the
# KB's tasks.
#
# Lines per task are data: a key SLOT_TASK (ask, confirm) or TASK (report) is
# used for that task, SLOT_TASK_KIND / TASK_KIND when the destination is of that
# KB kind (room, recipient), falling back to SLOT_KIND, SLOT, default_KIND and
# default. A workspace with a task of its own adds its lines the same way
# (docs/tasks.md).

# How an entity of a KB kind is named in a sentence ({name}: its KB name).
entity_name:
  room: "the {name}"
# The word for the request while no task is likely yet ("Is this request for Bob?").
unnamed_task: "request"

# The first request of a dialog (Algorithm 1's reword branch at the uniform belief).
opening: "How can I help you?"
# Algorithm 1: H(b) > h later in the dialog.
reword: "Please reword your service request."

# Wh-questions, one per slot.
ask:
  # {tasks}: the KB's tasks as a choice ("a delivery, a guidance or a navigation")
  task: "What can I do for you: {tasks}?"
  item: "What item should I bring?"
  recipient: "Who should I bring the item to?"
  recipient_guidance: "Where should I take you?"
  recipient_navigation: "Where should I go?"

# A wh-question about a slot whose value the robot has heard already (its most likely value holds at
# least the agent's ask_heard_min of the belief): the question says what was heard, so a yes or a
# no answers it (a yes confirms that value, a no denies it) as well as a name does. Same keys as ask.
ask_heard:
  task: "Is it a {task} you want, or something else?"
  item: "Should I bring the {item}, or another item?"
  recipient: "Is the {task} for {recipient}, or for someone else?"
  recipient_room: "Should I bring it to {destination}, or somewhere else?"
  recipient_guidance: "Should I take you to {destination}, or somewhere else?"
  recipient_navigation: "Should I go to {destination}, or somewhere else?"

# Before a confirming question about the value the previous question named already.
confirm_to_be_sure: "Just to be sure:"

# Confirming questions, per slot; per-task (TASK_VALUE for the task slot) and
# per-kind variants.
confirm:
  task: "Do you want a {task}?"
  task_guidance: "Should I take you somewhere?"
  task_navigation: "Should I go somewhere?"
  item: "Do you want me to deliver {item}?"
  recipient: "Is this {task} for {recipient}?"
  recipient_room: "Do you mean {destination}?"
  recipient_delivery_room: "Should I bring it to {destination}?"
  recipient_guidance: "Should I take you to {destination}?"
  recipient_navigation: "Should I go to {destination}?"

# Knowledge augmentation: ask the name of the entity the robot does not know.
augment:
  recipient: "It seems I do not know the person you are talking about. Please write their name so I can learn it."
  item: "It seems I do not know the item you are talking about. Please write its name so I can learn it."
# The same, when the word the robot did not know can be a name ({name}: that word, as written).
augment_heard_recipient: "I don't know {name} yet. Please write their name so I can learn it."
augment_heard_item: "I don't know {name} yet. Please write its name so I can learn it."
# After the name was learned (followed by the next question).
learned: "Thank you, now I know {name}."
# The same, when the person gave their own name to "Who are you?" ("i'm Nate").
introduced: "Nice to meet you, {name}."
# A request for two people ("to nate and ines"): the robot starts with the first ({name}) and says
# so; {recipient} is the other.
one_at_a_time: "I can do that for one person at a time, so I will start with {name}; ask me again for {recipient} after that."
# "no wait, his name is Nathan" after the report of a request for Nate, just learned: Nathan
# replaces him ({name}: the new name, {recipient}: the one taken back).
name_corrected: "Sorry, I had the name wrong: {name}, not {recipient}."
# A name spelled by voice, read back before it is learned; and after a no.
spelling_check: "{name}, {letters} — is that right?"
spelling_again: "Sorry, I heard it wrong. Please spell it again, one letter at a time."
# The name the user gave could not be used; the robot asks again.
bad_name: "Sorry, I could not use that as a name. Please write only the name, in letters (at most {max_words} words)."
# The "new" name is one the robot already knows.
known_name: "I already know {name}."
# An answer at the name prompt that says a known thing under another word ("joe means coffee"):
# the robot asks before it keeps the word ({word}: the new word, {known}: the known thing).
alias_question: "Is '{word}' another word for {known}?"
# A yes: the word is kept for the known thing (followed by the next question).
alias_learned: "Thank you, now I know that '{word}' means {known}."
# A no: the name is asked for again.
alias_denied: "All right, it is something else."
# a no to "Is 'latte' another word for coffee?" after the person named coffee at the name prompt
alias_not_kept: "All right, {known} then."
# An answer about a known thing with no word the robot did not know ("it's a kind of coffee" when
# the request named it in known words).
alias_no_word: "it says what the {kind_noun} is like, not its name"

# Reports, per task: the end of the dialog.
report:
  delivery: "I will bring the {item} to {recipient}."
  delivery_room: "I will bring the {item} to {destination}."
  guidance: "I will take you to {destination}."
  navigation: "I will go to {destination}."
  default: "I will do the {task} task for {recipient}."
  default_room: "I will do the {task} task in {destination}."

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
# An empty line: nothing is heard; said before the question again.
empty_line: "Sorry, I did not get that."
# After too many answers at the name prompt that were no usable name: the robot goes on without it.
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
# "yes" or "no" to a wh-question, or to "Who are you?": said before the question again.
yes_no_to_wh: "Sorry, a yes or no does not tell me that."
yes_no_to_who: "Sorry, I need your name."
# "Hello" to a question: a greeting back, then the question again.
greet_back: "Hello!"
# After the report: learning only from confirmed outcomes. The report, then this question.
report_check: "Is that right?"
# "yes" to it: the dialog ends and what it taught is kept.
report_confirmed: "Great, I will do that."
# After a confirmed dialog that taught a word the robot did not know (agent.yaml ask_new_words):
# {name} is the word or phrase, {item} what it would mean (word_check_gloss for a task, the
# item's or person's name otherwise).
word_check: "I did not know '{name}'. Does it mean {item}?"
word_check_gloss:
  delivery: bring
  navigation: go
  guidance: take you
word_check_yes: "Thank you, now I know that '{name}' means {item}."
word_check_no: "All right, I will not take '{name}' to mean {item}."
word_check_other: "All right, I will keep it in mind. Goodbye!"
word_check_bye: "Goodbye!"
# "no" to it: the dialog goes on (followed by the next question).
report_denied: "Sorry, let me get it right."
# No yes or no to it after several tries (agent max_name_attempts): nothing is done or kept.
report_unanswered: "I am not sure that is what you want, so I will not do it. Goodbye."
# At the name prompt: an answer that is no name ({name}: why), then the prompt again.
name_refused: "Sorry, I cannot learn that as a name: {name}."
name_again: "Please write only the {kind_noun}'s name (at most {max_words} words)."
# After a name the person cannot give (the second "i don't know" at the name prompt): no entity of
# that kind is added in this dialog, and the robot says what it can do instead, then asks on. Keys
# as in ask: KIND_TASK, else KIND.
name_given_up:
  recipient: "I can't take it to someone I don't know."
  recipient_guidance: "I can't take you to someone I don't know."
  recipient_navigation: "I can't go to someone I don't know."
  item: "I can't bring something I don't know."
# The same, when the next question is the wh-question of that slot: said in its place. Also the
# answer when the person names the unknown one again later in the dialog.
name_given_up_ask:
  recipient: "I can't take it to someone I don't know; who else should get it?"
  recipient_guidance: "I can't take you to someone I don't know; where else should I take you?"
  recipient_navigation: "I can't go to someone I don't know; where else should I go?"
  item: "I can't bring something I don't know; what else should I bring?"
# The first "i don't know" at the name prompt (the second: name_given_up).
name_dont_know: "That is all right. If you can, please write the {kind_noun}'s name; if not, say so and we go on without it."
