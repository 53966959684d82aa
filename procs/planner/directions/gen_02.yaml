# Directions through sim/worlds/gen_02.yaml (chair world generate --seed 2),
# written by hand. The world start is in auditorium_2, off hallway_4 (the
# north arm from lobby_1, where four hallways meet).
world: gen_02
directions:
  - id: g2-01
    text: go to the kitchen
    goal: {region: kitchen_1}
    route: [auditorium_2, hallway_4, kitchen_1]
  - id: g2-02
    text: go to the kitchen at the end of the hallway
    goal: {region: kitchen_1}
    route: [auditorium_2, hallway_4, kitchen_1]
  - id: g2-03
    text: go to the stairwell with the trash can
    goal: {region: stairwell_1}
    route: [auditorium_2, hallway_4, stairwell_1]
  - id: g2-04
    text: go to the reception with the desk
    goal: {region: reception_2}
    route: [auditorium_2, hallway_4, reception_2]
  - id: g2-05
    text: go down the hallway to the lobby
    goal: {region: lobby_1}
    route: [auditorium_2, hallway_4, lobby_1]
  - id: g2-06
    text: go down the hallway, then go to the bathroom with the trash can
    goal: {region: bathroom_1}
    route: [auditorium_2, hallway_4, lobby_1, hallway_2, bathroom_1]
  - id: g2-07
    text: go to the elevators
    goal: {region: elevators_1}
    route: [auditorium_2, hallway_4, lobby_1, hallway_2, elevators_1]
  - id: g2-08
    text: go to the lounge with the plant
    goal: {region: lounge_1}
    route: [auditorium_2, hallway_4, lobby_1, hallway_2, elevators_1, hallway_6, lounge_1]
  - id: g2-09
    text: go to the library with the cabinet
    goal: {region: library_1}
    route: [auditorium_2, hallway_4, lobby_1, hallway_1, library_1]
  - id: g2-10
    text: go to the auditorium next to the library
    goal: {region: auditorium_1}
    route: [auditorium_2, hallway_4, lobby_1, hallway_1, auditorium_1]
  - id: g2-11
    text: go to the table in the lobby
    goal: {landmark: table_1}
    radius: 1.5
    route: [auditorium_2, hallway_4, lobby_1, hallway_5, lobby_3]
  - id: g2-12
    text: go to the cafeteria
    start: {pose: [15.0, 5.0, -90.0]}
    goal: {region: cafeteria_1}
    route: [lobby_2, hallway_2, lobby_1, hallway_5, cafeteria_1]
  - id: g2-13
    text: go to the storage room
    start: {pose: [15.0, 5.0, -90.0]}
    goal: {region: storage_1}
    route: [lobby_2, hallway_2, elevators_1, hallway_3, storage_1]
