# The paper's human-participant setting (Amiri et al. 2019, section IV): delivery requests over
# 7 items x 7 people, of which the robot knows 5 and 5 (kb/domain.lp); participants pick a card
# (an item and a person) and ask for it in their own words. About 8% of the 49 requests name both
# an unknown item and an unknown person, 20% only an unknown item, 20% only an unknown person.
task: delivery
items: [coffee, coke, hamburger, sandwich, apple, pop, latte]
people: [Alice, Bob, Carol, Dave, Ellen, Dennis, Priya]
unknown_to_the_robot:
  items: [pop, latte]
  people: [Dennis, Priya]
