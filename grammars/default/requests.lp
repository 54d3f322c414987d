% Which requests the robot can carry out: the dialog's state space is built from request/3.
%
% request(TASK, ITEM, RECIPIENT): ITEM is the constant none for a task that carries no item.
% carries_item(TASK): the task brings an item to the recipient (delivery); the others do not
%   (guidance takes the speaker to the recipient).
% excluded(TASK, ITEM, RECIPIENT): an extension point for rules of your own in another .lp file,
%   e.g. guidance only to people with an office:
%     excluded(guidance, none, R) :- recipient(R), not has_office(R).
%     has_office(R) :- office(R, _).

carries_item(delivery).
#defined excluded/3.

request(T, I, R) :- task(T), carries_item(T), item(I), recipient(R), not excluded(T, I, R).
request(T, none, R) :- task(T), not carries_item(T), recipient(R), not excluded(T, none, R).

% entity(KIND, IDENTIFIER): every entity with its kind.
entity(task, X) :- task(X).
entity(item, X) :- item(X).
entity(recipient, X) :- recipient(X).
entity(room, X) :- room(X).

% An identifier names one thing: it has at most one kind.
:- entity(K1, X), entity(K2, X), K1 < K2.
