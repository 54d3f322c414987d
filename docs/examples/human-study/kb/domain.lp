% Entities of the knowledge base, one per line: KIND(IDENTIFIER). name(IDENTIFIER, "SURFACE FORM").
% The kb package rewrites this file on every change; put rules and facts of your own in other .lp files.
% The paper's human study: one task, the 5 items and 5 people the robot knows (study.yaml has all 7 x 7).
task(delivery). name(delivery, "delivery").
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
