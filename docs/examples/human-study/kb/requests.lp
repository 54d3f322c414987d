% Which requests the robot can carry out: the dialog's state space is built from request/3.
%
% request(TASK, ITEM, DESTINATION): ITEM is the constant none for a task that carries no item;
%   DESTINATION, the request's third slot (`recipient` in kb.Request), is a person or a room.
%
% Tasks are data. Each task is described by facts, and the two rules below derive its requests:
%   task(T).                 the task itself (with its name/2, in domain.lp or a file of your own)
%   carries_item(T).         the task brings an item to its destination; without this fact the
%                            request has no item
%   destination_kind(T, K).  the task goes to the entities of kind K (recipient: people, room:
%                            rooms), one fact per kind; a task with no such fact has no request
% A workspace adds a task of its own with such facts in an .lp file of its own, e.g.
%     task(cleaning). name(cleaning, "cleaning"). destination_kind(cleaning, room).
% (see docs/tasks.md).
%
% excluded(TASK, ITEM, DESTINATION): an extension point for rules of your own in another .lp file,
%   e.g. guidance only to people with an office (rooms stay allowed):
%     excluded(guidance, none, R) :- recipient(R), not has_office(R).
%     has_office(R) :- office(R, _).
%
% role(PERSON, ROLE): PERSON is also called by the phrase name(ROLE, "..."), e.g. "the lab
%   supervisor". The kb package writes roles into domain.lp (KnowledgeBase.add_role); the phrase
%   becomes a word of the workspace lexicon for PERSON.

% delivery: "bring coffee to alice", "take the sandwich to the kitchen"
carries_item(delivery).
destination_kind(delivery, recipient). destination_kind(delivery, room).
% guidance: "take me to alice", "guide me to the lab" (the speaker goes along)
destination_kind(guidance, recipient). destination_kind(guidance, room).
% navigation: "go to dave", "walk to the lab" (the robot goes alone)
destination_kind(navigation, recipient). destination_kind(navigation, room).

#defined excluded/3.
#defined carries_item/1.
#defined destination_kind/2.
#defined role/2.

% destination(TASK, D): D is an entity of a kind TASK goes to.
destination(T, D) :- destination_kind(T, K), entity(K, D).

request(T, I, D) :- task(T), carries_item(T), item(I), destination(T, D), not excluded(T, I, D).
request(T, none, D) :- task(T), not carries_item(T), destination(T, D), not excluded(T, none, D).

% entity(KIND, IDENTIFIER): every entity with its kind.
entity(task, X) :- task(X).
entity(item, X) :- item(X).
entity(recipient, X) :- recipient(X).
entity(room, X) :- room(X).

% An identifier names one thing: it has at most one kind.
:- entity(K1, X), entity(K2, X), K1 < K2.
% Only a person has a role, and a role is not also an entity.
:- role(P, _), entity(K, P), K != recipient.
:- role(_, R), entity(_, R).
