# nav_msgs/msg/Path on 'backbone' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /backbone nav_msgs/msg/Path "$(cat msg_examples/messages/backbone.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
poses:
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: 0.0
      y: 0.0
      z: 0.0
    orientation:
      x: 0.0
      y: 0.0
      z: 0.0
      w: 1.0
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: 0.0
      y: 0.0
      z: 0.019
    orientation:
      x: 0.0
      y: 0.0
      z: 0.0
      w: 1.0
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -6.66023524849363e-19
      y: 0.0
      z: 0.031
    orientation:
      x: 0.0
      y: -5.550196040411358e-17
      z: 0.0
      w: 1.0
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.8614668035772384e-18
      y: -0.003002686298122629
      z: 0.043425730342469326
    orientation:
      x: 0.23488978833053176
      y: -3.956627572263601e-17
      z: 1.3036843731251793e-17
      w: 0.9720220096983596
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -3.325771899128785e-18
      y: -0.008482319356778609
      z: 0.05410157323858224
    orientation:
      x: 0.23488978833053176
      y: -8.93642131733928e-17
      z: 1.003137837354207e-18
      w: 0.9720220096983596
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -5.1918428203645345e-18
      y: -0.016381016610571057
      z: 0.06389658916675828
    orientation:
      x: 0.4273194492659318
      y: -7.521751547544704e-17
      z: 2.2042893558670326e-17
      w: 0.9041007069342777
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -7.100714982731727e-18
      y: -0.025653172198605342
      z: 0.07151414328545573
    orientation:
      x: 0.4273194492659318
      y: -1.1310202627680254e-16
      z: 4.13693665898028e-18
      w: 0.9041007069342777
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -9.230863743660277e-18
      y: -0.0363058267394378
      z: 0.07775711425693471
    orientation:
      x: 0.5639594997050612
      y: -1.0235876026595636e-16
      z: 2.5949947090503242e-17
      w: 0.8258024477394198
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.1289558171196102e-17
      y: -0.04748308598621392
      z: 0.08212390664155272
    orientation:
      x: 0.5639594997050612
      y: -1.2859539405407889e-16
      z: 8.032345967379134e-18
      w: 0.8258024477394198
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.3442779351122334e-17
      y: -0.059269070982982223
      z: 0.08522175323414823
    orientation:
      x: 0.6553121280111835
      y: -1.209911698036769e-16
      z: 2.6765844803835562e-17
      w: 0.7553582030278444
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.5502357467443304e-17
      y: -0.07114896037746735
      z: 0.08691533759130313
    orientation:
      x: 0.6553121280111835
      y: -1.390654790188185e-16
      z: 1.1085451069275211e-17
      w: 0.7553582030278444
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.7584852029832955e-17
      y: -0.08323917911819712
      z: 0.08756692366316123
    orientation:
      x: 0.7189976210665155
      y: -1.335045615821616e-16
      z: 2.6749054398964782e-17
      w: 0.6950125329090774
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.958770307423482e-17
      y: -0.09523227570475007
      z: 0.08715994176477782
    orientation:
      x: 0.7189976210665155
      y: -1.4726204252755247e-16
      z: 1.2516798715457573e-17
      w: 0.6950125329090774
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -2.1641390241165254e-17
      y: -0.10622594757575694
      z: 0.08678687502459302
    orientation:
      x: 0.7189976210665155
      y: -1.4726204252755247e-16
      z: 1.2516798715457573e-17
      w: 0.6950125329090774
