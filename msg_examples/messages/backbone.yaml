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
      x: -1.0845922151871556e-18
      y: 0.0
      z: 0.031
    orientation:
      x: 0.0
      y: -9.038268459892964e-17
      z: 0.0
      w: 1.0
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -3.1468724399046904e-18
      y: -0.0030026862981226265
      z: 0.043425730342469326
    orientation:
      x: 0.23488978833053165
      y: -7.347110735421532e-17
      z: 2.1229969654187786e-17
      w: 0.9720220096983597
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -5.591848137159975e-18
      y: -0.008482319356778604
      z: 0.05410157323858224
    orientation:
      x: 0.23488978833053165
      y: -1.4237805291200271e-16
      z: 4.578558785832159e-18
      w: 0.9720220096983597
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -8.625671374872028e-18
      y: -0.01638101661057105
      z: 0.06389658916675828
    orientation:
      x: 0.4273194492659317
      y: -1.264017313468885e-16
      z: 3.63056732462175e-17
      w: 0.9041007069342778
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.1733822244937894e-17
      y: -0.025653172198605332
      z: 0.07151414328545573
    orientation:
      x: 0.4273194492659317
      y: -1.8198676839335178e-16
      z: 1.003363603184137e-17
      w: 0.9041007069342778
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.518659707128576e-17
      y: -0.03630582673943779
      z: 0.07775711425693473
    orientation:
      x: 0.563959499705061
      y: -1.6946354222147683e-16
      z: 4.258806593427437e-17
      w: 0.8258024477394199
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -1.850036593230481e-17
      y: -0.0474830859862139
      z: 0.08212390664155274
    orientation:
      x: 0.563959499705061
      y: -2.0604368206627014e-16
      z: 1.7606646440443457e-17
      w: 0.8258024477394199
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -2.192649678205174e-17
      y: -0.059269070982982196
      z: 0.08522175323414824
    orientation:
      x: 0.6553121280111833
      y: -1.968214859998108e-16
      z: 4.519592052701733e-17
      w: 0.7553582030278447
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -2.5257692025062852e-17
      y: -0.07114896037746732
      z: 0.08691533759130314
    orientation:
      x: 0.6553121280111833
      y: -2.2665286664978497e-16
      z: 1.93156620524488e-17
      w: 0.7553582030278447
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -2.8670995263915886e-17
      y: -0.08323917911819709
      z: 0.08756692366316125
    orientation:
      x: 0.7189976210665153
      y: -2.2003346679252458e-16
      z: 4.2624677471485007e-17
      w: 0.6950125329090775
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -3.1845172359566054e-17
      y: -0.09523227570475004
      z: 0.08715994176477786
    orientation:
      x: 0.7189976210665153
      y: -2.3390369792159087e-16
      z: 2.8275780562102193e-17
      w: 0.6950125329090775
- header:
    stamp:
      sec: 1700000000
      nanosec: 0
    frame_id: base_link
  pose:
    position:
      x: -3.497435957657541e-17
      y: -0.10622594757575692
      z: 0.08678687502459308
    orientation:
      x: 0.7189976210665153
      y: -2.3390369792159087e-16
      z: 2.8275780562102193e-17
      w: 0.6950125329090775
