# The thesis's setup (ch. 7): four modes, the three tasks inside interactive mode.
#   grab near a box: hold it (released when the grab ends)
#   grab near a drawer socket: hold it in strict one-axis mode
#   pin (or touch) near a button: click it
#   swipes in iterative mode: 10 cm steps the way the hand swiped
#   playback: pinch plays / stops the path, swipe left rewinds, the left hand's grab scrubs it;
#     while stopped, the keys key.scrub_back / key.scrub_forward (the dashboard's [ and ]) step along it
#   hold point for 2 s: next mode (live -> interactive -> iterative -> playback -> live)
version: 1
description: the thesis's modes and tasks
gestures: ../gestures/thesis.yaml
scene: ../scenes/all_tasks.yaml   # for checking names; a scenario brings its own scene
settings:
  debounce_s: 0.1      # a static gesture counts once it has lasted this long
  release_s: 0.6       # and ends once it has been gone this long (bench/release_hold.py, mmhgr left one user out)
  stale_s: 0.1         # no hand frame for this long: hold the arm
  max_speed: 0.25      # m/s, commanded tool speed
initial: interactive
paths:
  demo:
    speed: 0.1
    points:
      - {pose: home}
      - {position: [0.55, 0.20, 0.15]}
      - {position: [0.60, -0.20, 0.15]}
      - {pose: home}
states:
  - name: live                       # 7.1.2: the tool follows the palm
    on_enter: [follow_on]
    on_exit: [follow_off]
  - name: interactive                # 7.1.3 and 7.1.5
    on_enter: [follow_on]
    on_exit: [follow_off]
    initial: free
    children:
      - free
      - name: holding_box
        on_enter: [attach]
        on_exit: [detach]
      - name: holding_socket
        on_enter: [attach, strict_axis_on]
        on_exit: [strict_axis_off, detach]
      - name: clicking
        on_enter: [click]
  - name: iterative                  # 7.1.6
    on_enter: [hold]
  - name: playback                   # 7.1.4, two hands at once
    on_enter: [hold]
    on_exit: [stop, scrub_off]
    parallel:
      - name: timeline               # the left hand scrubs
        initial: idle
        children: [idle, scrubbing]
      - name: player                 # the right hand plays and stops
        initial: stopped
        children: [stopped, playing]
transitions:
  # pick / place, drawer, button
  - {trigger: grab.onset, source: interactive/free, dest: interactive/holding_box, guard: near(box)}
  - {trigger: grab.onset, source: interactive/free, dest: interactive/holding_socket, guard: near(drawer)}
  - {trigger: grab.offset, source: [interactive/holding_box, interactive/holding_socket], dest: interactive/free}
  - {trigger: pin, source: interactive/free, dest: interactive/clicking, guard: near(button)}
  - {trigger: touch, source: interactive/free, dest: interactive/clicking, guard: near(button)}
  - {trigger: robot.clicked, source: interactive/clicking, dest: interactive/free}
  - {trigger: robot.blocked, source: interactive/clicking, dest: interactive/free}
  # iterative steps
  - {trigger: swipe_left, source: iterative, actions: ["step_move(left)"]}
  - {trigger: swipe_right, source: iterative, actions: ["step_move(right)"]}
  - {trigger: swipe_up, source: iterative, actions: ["step_move(up)"]}
  - {trigger: swipe_down, source: iterative, actions: ["step_move(down)"]}
  - {trigger: swipe_forward, source: iterative, actions: ["step_move(forward)"]}
  - {trigger: swipe_back, source: iterative, actions: ["step_move(back)"]}
  # playback
  - {trigger: pinch.onset, source: playback/player/stopped, dest: playback/player/playing, actions: ["play(demo)"]}
  - {trigger: pinch.onset, source: playback/player/playing, dest: playback/player/stopped, actions: [stop]}
  - {trigger: robot.reached, source: playback/player/playing, dest: playback/player/stopped}
  - {trigger: swipe_left, source: playback/player/stopped, actions: [rewind]}
  - {trigger: left:grab.onset, source: playback/timeline/idle, dest: playback/timeline/scrubbing, actions: ["scrub_on(left)"]}
  - {trigger: left:grab.offset, source: playback/timeline/scrubbing, dest: playback/timeline/idle, actions: [scrub_off]}
  - {trigger: key.scrub_forward, source: playback/player/stopped, actions: ["scrub_step(0.05)"]}
  - {trigger: key.scrub_back, source: playback/player/stopped, actions: ["scrub_step(-0.05)"]}
  # modes
  - {trigger: point.hold:2, source: live, dest: interactive}
  - {trigger: point.hold:2, source: interactive/free, dest: iterative, unless: near}   # near an object, pointing is for it
  - {trigger: point.hold:2, source: iterative, dest: playback}
  - {trigger: point.hold:2, source: playback, dest: live}
  # safety: a lost hand stops playback
  - {trigger: no_hand, source: playback/player/playing, dest: playback/player/stopped, actions: [stop]}
