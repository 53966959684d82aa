# Directions through sim/worlds/paper_office.yaml, written by hand.
# The chair starts in office_1 (north side, west end of the 24 m hallway)
# unless an entry says otherwise. Landmarks: fountain_1 (hallway, by the
# office_4 door), printer_1 (copy room), table_1 and cabinet_1 (kitchen),
# couch_1 (lounge), desk_1 (office_1).
world: paper_office
directions:
  - id: po-01
    text: go to the kitchen that is down the hallway
    goal: {region: kitchen_1}
    route: [office_1, hall_1, kitchen_1]
  - id: po-02
    text: go to the kitchen
    goal: {region: kitchen_1}
    route: [office_1, hall_1, kitchen_1]
  - id: po-03
    text: go down the hallway past the water fountain and into the kitchen
    goal: {region: kitchen_1}
    route: [office_1, hall_1, kitchen_1]
  - id: po-04
    text: leave the office, go down the hallway, and enter the kitchen at the end
    goal: {region: kitchen_1}
    route: [office_1, hall_1, kitchen_1]
  - id: po-05
    text: go to the copy room with the printer
    goal: {region: copy_1}
    route: [office_1, hall_1, copy_1]
  - id: po-06
    text: go to the lab across the hallway
    goal: {region: lab_1}
    route: [office_1, hall_1, lab_1]
  - id: po-07
    text: go to the bathroom
    goal: {region: bathroom_1}
    route: [office_1, hall_1, bathroom_1]
  - id: po-08
    text: go out into the hallway and then go to the conference room
    goal: {region: conference_1}
    route: [office_1, hall_1, conference_1]
  - id: po-09
    text: go to the water fountain in the hallway
    goal: {landmark: fountain_1}
    radius: 1.5
    route: [office_1, hall_1]
  - id: po-10
    text: go to the storage room at the end of the hallway
    goal: {region: storage_1}
    route: [office_1, hall_1, storage_1]
  - id: po-11
    text: go back down the hallway to the bathroom
    start: {pose: [22.0, 3.7, -90.0]}
    goal: {region: bathroom_1}
    route: [kitchen_1, hall_1, bathroom_1]
  - id: po-12
    text: go to the couch in the lounge
    goal: {landmark: couch_1}
    radius: 1.5
    route: [office_1, hall_1, lounge_1]
  - id: po-13
    text: go to the lounge that is past the water fountain
    goal: {region: lounge_1}
    route: [office_1, hall_1, lounge_1]
  - id: po-14
    text: take me to the table in the kitchen
    goal: {landmark: table_1}
    radius: 1.5
    route: [office_1, hall_1, kitchen_1]
  - id: po-15
    text: go to the cabinet in the kitchen down the hall
    start: {pose: [6.0, -2.5, 90.0]}
    goal: {landmark: cabinet_1}
    radius: 1.5
    route: [lab_1, hall_1, kitchen_1]
  - id: po-16
    text: go through the hallway to the office next to the kitchen
    goal: {region: office_3}
    route: [office_1, hall_1, office_3]
  - id: po-17
    text: from the lounge go to the conference room across the hall
    start: {pose: [16.0, -2.5, 90.0]}
    goal: {region: conference_1}
    route: [lounge_1, hall_1, conference_1]
  - id: po-18
    text: go past the water fountain to the kitchen
    start: {pose: [1.5, -2.5, 90.0]}
    goal: {region: kitchen_1}
    route: [bathroom_1, hall_1, kitchen_1]
  - id: po-19
    text: leave the office, turn left and go down the hallway to the lounge
    goal: {region: lounge_1}
    route: [office_1, hall_1, lounge_1]
  - id: po-20
    text: go into the hallway, go past the water fountain, and then enter the kitchen
    goal: {region: kitchen_1}
    route: [office_1, hall_1, kitchen_1]
