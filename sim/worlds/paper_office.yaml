name: paper_office
description: >
  The paper's simulated environment: the chair starts in an office on a long
  (24 m) hallway with rooms on both sides; the kitchen is at the far end of
  the hallway, so "the kitchen down the hallway" carries information.
wall_height: 2.5
wall_thickness: 0.1
regions:
  - id: hall_1
    type: hallway
    polygon: [[0, 0], [24, 0], [24, 2.4], [0, 2.4]]
    tags:
      - {id: 20, at: [0.05, 1.2], yaw: 0}
      - {id: 21, at: [23.95, 1.2], yaw: 180}
      - {id: 22, at: [4.0, 2.35], yaw: -90}
      - {id: 23, at: [8.5, 0.05], yaw: 90}
      - {id: 24, at: [12.0, 2.35], yaw: -90}
      - {id: 25, at: [19.0, 0.05], yaw: 90}
      - {id: 26, at: [16.0, 2.35], yaw: -90}
      - {id: 27, at: [3.5, 0.05], yaw: 90}
  # north side
  - id: office_1
    type: office
    polygon: [[0, 2.4], [4, 2.4], [4, 7.4], [0, 7.4]]
    tags:
      - {id: 40, at: [2.0, 7.35], yaw: -90}
      - {id: 41, at: [0.05, 4.5], yaw: 0}
      - {id: 45, at: [3.95, 3.4], yaw: 180}
      - {id: 46, at: [0.05, 3.4], yaw: 0}
  - id: office_2
    type: office
    polygon: [[4, 2.4], [8, 2.4], [8, 7.4], [4, 7.4]]
    tags:
      - {id: 42, at: [6.0, 7.35], yaw: -90}
      - {id: 47, at: [7.95, 3.4], yaw: 180}
      - {id: 48, at: [4.05, 3.4], yaw: 0}
  - id: conference_1
    type: conference_room
    polygon: [[8, 2.4], [13, 2.4], [13, 7.4], [8, 7.4]]
    tags:
      - {id: 120, at: [10.5, 7.35], yaw: -90}
      - {id: 121, at: [12.95, 3.4], yaw: 180}
      - {id: 122, at: [8.05, 3.4], yaw: 0}
  - id: copy_1
    type: copy_room
    polygon: [[13, 2.4], [16, 2.4], [16, 7.4], [13, 7.4]]
    tags:
      - {id: 260, at: [14.5, 7.35], yaw: -90}
      - {id: 261, at: [15.95, 3.4], yaw: 180}
      - {id: 262, at: [13.05, 3.4], yaw: 0}
  - id: office_3
    type: office
    polygon: [[16, 2.4], [20, 2.4], [20, 7.4], [16, 7.4]]
    tags:
      - {id: 43, at: [18.0, 7.35], yaw: -90}
      - {id: 49, at: [19.95, 3.4], yaw: 180}
      - {id: 50, at: [16.05, 3.4], yaw: 0}
  - id: kitchen_1
    type: kitchen
    polygon: [[20, 2.4], [24, 2.4], [24, 7.4], [20, 7.4]]
    tags:
      - {id: 0, at: [22.0, 7.35], yaw: -90}
      - {id: 1, at: [23.95, 4.5], yaw: 180}
      - {id: 2, at: [23.95, 3.4], yaw: 180}
      - {id: 3, at: [20.05, 3.4], yaw: 0}
  # south side
  - id: bathroom_1
    type: bathroom
    polygon: [[0, -5], [3, -5], [3, 0], [0, 0]]
    tags:
      - {id: 140, at: [1.5, -4.95], yaw: 90}
      - {id: 141, at: [2.95, -1.0], yaw: 180}
      - {id: 142, at: [0.05, -1.0], yaw: 0}
  - id: lab_1
    type: lab
    polygon: [[3, -5], [9, -5], [9, 0], [3, 0]]
    tags:
      - {id: 60, at: [6.0, -4.95], yaw: 90}
      - {id: 61, at: [8.95, -1.0], yaw: 180}
      - {id: 62, at: [3.05, -1.0], yaw: 0}
  - id: office_4
    type: office
    polygon: [[9, -5], [13, -5], [13, 0], [9, 0]]
    tags:
      - {id: 44, at: [11.0, -4.95], yaw: 90}
      - {id: 51, at: [12.95, -1.0], yaw: 180}
      - {id: 52, at: [9.05, -1.0], yaw: 0}
  - id: lounge_1
    type: lounge
    polygon: [[13, -5], [19, -5], [19, 0], [13, 0]]
    tags:
      - {id: 180, at: [16.0, -4.95], yaw: 90}
      - {id: 181, at: [18.95, -1.0], yaw: 180}
      - {id: 182, at: [13.05, -1.0], yaw: 0}
  - id: storage_1
    type: storage_room
    polygon: [[19, -5], [24, -5], [24, 0], [19, 0]]
    tags:
      - {id: 280, at: [21.5, -4.95], yaw: 90}
      - {id: 281, at: [23.95, -1.0], yaw: 180}
      - {id: 282, at: [19.05, -1.0], yaw: 0}
openings:
  - {between: [office_1, hall_1], center: [2.0, 2.4], width: 1.2}
  - {between: [office_2, hall_1], center: [6.0, 2.4], width: 1.2}
  - {between: [conference_1, hall_1], center: [10.5, 2.4], width: 1.4}
  - {between: [copy_1, hall_1], center: [14.5, 2.4], width: 1.2}
  - {between: [office_3, hall_1], center: [18.0, 2.4], width: 1.2}
  - {between: [kitchen_1, hall_1], center: [22.0, 2.4], width: 1.4}
  - {between: [bathroom_1, hall_1], center: [1.5, 0.0], width: 1.2}
  - {between: [lab_1, hall_1], center: [6.0, 0.0], width: 1.4}
  - {between: [office_4, hall_1], center: [11.0, 0.0], width: 1.2}
  - {between: [lounge_1, hall_1], center: [16.0, 0.0], width: 1.6}
  - {between: [storage_1, hall_1], center: [21.5, 0.0], width: 1.2}
landmarks:
  - {id: fountain_1, type: water_fountain, at: [12.5, 0.3], size: [0.4, 0.4, 1.0]}
  - {id: desk_1, type: desk, at: [3.2, 6.6], size: [1.2, 0.7, 0.75]}
  - {id: printer_1, type: printer, at: [15.5, 6.9], size: [0.6, 0.6, 1.0]}
  - {id: table_1, type: table, at: [22.0, 5.0], size: [1.2, 0.8, 0.75]}
  - {id: cabinet_1, type: cabinet, at: [23.6, 6.5], size: [0.6, 1.2, 2.0]}
  - {id: couch_1, type: couch, at: [14.5, -4.4], size: [2.0, 0.8, 0.8]}
start: {pose: [2.0, 5.0, -90]}
