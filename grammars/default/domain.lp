% Entities of the knowledge base, one per line: KIND(IDENTIFIER). name(IDENTIFIER, "SURFACE FORM").
% and roles, one per line: role(PERSON, ROLE). name(ROLE, "PHRASE").
% The kb package rewrites this file on every change; put rules and facts of your own in other .lp files.
task(delivery). name(delivery, "delivery").
task(guidance). name(guidance, "guidance").
task(navigation). name(navigation, "navigation").
item(coffee). name(coffee, "coffee").
item(coke). name(coke, "coke").
item(hamburger). name(hamburger, "hamburger").
item(sandwich). name(sandwich, "sandwich").
item(apple). name(apple, "apple").
recipient(alice). name(alice, "Alice").
recipient(bob). name(bob, "Bob").
recipient(carol). name(carol, "Carol").
recipient(dave). name(dave, "Dave").
recipient(ellen). name(ellen, "Ellen").
room(kitchen). name(kitchen, "kitchen").
room(office). name(office, "office").
room(lab). name(lab, "lab").
room(conference_room). name(conference_room, "conference room").
role(bob, lab_supervisor). name(lab_supervisor, "lab supervisor").
role(carol, pr_director). name(pr_director, "PR director").
