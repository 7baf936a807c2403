<?xml version="1.0"?>
<!-- A full-size humanoid written for gaitlab (not a real robot): 1.0 m from hip to sole, 87 kg.
     Rooted at the pelvis (REP 103: x forward, y left, z up), so the right leg is traversed from
     foot to pelvis, against its joints' URDF direction, when gaitlab builds its chain.
     Legs: hip yaw, roll, pitch (axes meeting at the hip centre), knee, ankle pitch and roll
     (meeting at the ankle); 0.45 m thigh and shin, the ankle 0.10 m above the sole; box feet
     0.24 x 0.12 m. Upper body: torso, head, two arms (shoulder pitch and roll, elbow), meant to be
     locked; a 0.4 kg battery on the left of the torso makes the robot slightly asymmetric, as
     real robots are (gaitlab import needs its symmetrize option). Links are boxes of uniform density;
     limits are those of a full-size electric humanoid (100-300 N m, 6-9 rad/s). -->
<robot name="humanoid">
  <link name="pelvis">
    <inertial><origin xyz="0.0 0.0 0.02" rpy="0 0 0"/><mass value="10.0"/><inertia ixx="0.0913333333" ixy="0" ixz="0" iyy="0.0566666667" iyz="0" izz="0.1153333333"/></inertial>
  </link>
  <link name="torso">
    <inertial><origin xyz="-0.01 0.0 0.22" rpy="0 0 0"/><mass value="24.0"/><inertia ixx="0.6184" ixy="0" ixz="0" iyy="0.484" iyz="0" izz="0.328"/></inertial>
  </link>
  <link name="battery">
    <inertial><origin xyz="0.0 0.0 0.0" rpy="0 0 0"/><mass value="0.4"/><inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.0004533333" iyz="0" izz="0.0004533333"/></inertial>
  </link>
  <link name="head">
    <inertial><origin xyz="0.01 0.0 0.1" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="0.0336666667" ixy="0" ixz="0" iyy="0.0368333333" iyz="0" izz="0.0301666667"/></inertial>
  </link>
  <joint name="waist_yaw" type="revolute"><parent link="pelvis"/><child link="torso"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.0" upper="1.0" velocity="3.0" effort="150"/></joint>
  <joint name="battery_mount" type="fixed"><parent link="torso"/><child link="battery"/><origin xyz="-0.05 0.08 0.15" rpy="0 0 0"/></joint>
  <joint name="neck_pitch" type="revolute"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.48" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.8" velocity="3.0" effort="20"/></joint>
  <link name="l_shoulder">
    <inertial><origin xyz="0 0.02 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.0010666667" ixy="0" ixz="0" iyy="0.0010666667" iyz="0" izz="0.0010666667"/></inertial>
  </link>
  <link name="l_upper_arm">
    <inertial><origin xyz="0 0 -0.14" rpy="0 0 0"/><mass value="2.5"/><inertia ixx="0.0176666667" ixy="0" ixz="0" iyy="0.0176666667" iyz="0" izz="0.0026666667"/></inertial>
  </link>
  <link name="l_forearm">
    <inertial><origin xyz="0 0 -0.14" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.0138833333" ixy="0" ixz="0" iyy="0.0138833333" iyz="0" izz="0.0016333333"/></inertial>
  </link>
  <joint name="l_shoulder_pitch" type="revolute"><parent link="torso"/><child link="l_shoulder"/><origin xyz="0 0.22 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.0" upper="1.0" velocity="5" effort="80"/></joint>
  <joint name="l_shoulder_roll" type="revolute"><parent link="l_shoulder"/><child link="l_upper_arm"/><origin xyz="0 0.03 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="2.5" velocity="5" effort="60"/></joint>
  <joint name="l_elbow" type="revolute"><parent link="l_upper_arm"/><child link="l_forearm"/><origin xyz="0 0 -0.28" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.3" upper="0" velocity="5" effort="40"/></joint>
  <link name="l_hip_yaw_link">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.00205" ixy="0" ixz="0" iyy="0.00205" iyz="0" izz="0.0025"/></inertial>
  </link>
  <link name="l_hip_roll_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.0033333333" ixy="0" ixz="0" iyy="0.0040666667" iyz="0" izz="0.0040666667"/></inertial>
  </link>
  <link name="l_thigh">
    <inertial><origin xyz="0 0.01 -0.2" rpy="0 0 0"/><mass value="8.0"/><inertia ixx="0.1480666667" ixy="0" ixz="0" iyy="0.1480666667" iyz="0" izz="0.0261333333"/></inertial>
  </link>
  <link name="l_shin">
    <inertial><origin xyz="0 0 -0.19" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.0708333333" ixy="0" ixz="0" iyy="0.0708333333" iyz="0" izz="0.0066666667"/></inertial>
  </link>
  <link name="l_ankle">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.0008333333" ixy="0" ixz="0" iyy="0.0008333333" iyz="0" izz="0.0010666667"/></inertial>
  </link>
  <link name="l_foot">
    <inertial><origin xyz="0.03 0 -0.07" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0074" iyz="0" izz="0.009"/></inertial>
    <collision><origin xyz="0.03 0 -0.09" rpy="0 0 0"/><geometry><box size="0.24 0.12 0.02"/></geometry></collision>
  </link>
  <joint name="l_hip_yaw" type="revolute"><parent link="pelvis"/><child link="l_hip_yaw_link"/><origin xyz="0 0.1 -0.08" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-0.4" upper="1.0" velocity="6" effort="100"/></joint>
  <joint name="l_hip_roll" type="revolute"><parent link="l_hip_yaw_link"/><child link="l_hip_roll_link"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.4" upper="0.6" velocity="6" effort="160"/></joint>
  <joint name="l_hip_pitch" type="revolute"><parent link="l_hip_roll_link"/><child link="l_thigh"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.0" upper="0.7" velocity="8" effort="200"/></joint>
  <joint name="l_knee" type="revolute"><parent link="l_thigh"/><child link="l_shin"/><origin xyz="0 0 -0.45" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="0.0" upper="2.4" velocity="9" effort="300"/></joint>
  <joint name="l_ankle_pitch" type="revolute"><parent link="l_shin"/><child link="l_ankle"/><origin xyz="0 0 -0.45" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="0.8" velocity="8" effort="200"/></joint>
  <joint name="l_ankle_roll" type="revolute"><parent link="l_ankle"/><child link="l_foot"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" velocity="8" effort="120"/></joint>
  <link name="r_shoulder">
    <inertial><origin xyz="0 -0.02 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.0010666667" ixy="0" ixz="0" iyy="0.0010666667" iyz="0" izz="0.0010666667"/></inertial>
  </link>
  <link name="r_upper_arm">
    <inertial><origin xyz="0 0 -0.14" rpy="0 0 0"/><mass value="2.5"/><inertia ixx="0.0176666667" ixy="0" ixz="0" iyy="0.0176666667" iyz="0" izz="0.0026666667"/></inertial>
  </link>
  <link name="r_forearm">
    <inertial><origin xyz="0 0 -0.14" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.0138833333" ixy="0" ixz="0" iyy="0.0138833333" iyz="0" izz="0.0016333333"/></inertial>
  </link>
  <joint name="r_shoulder_pitch" type="revolute"><parent link="torso"/><child link="r_shoulder"/><origin xyz="0 -0.22 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.0" upper="1.0" velocity="5" effort="80"/></joint>
  <joint name="r_shoulder_roll" type="revolute"><parent link="r_shoulder"/><child link="r_upper_arm"/><origin xyz="0 -0.03 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-2.5" upper="0.3" velocity="5" effort="60"/></joint>
  <joint name="r_elbow" type="revolute"><parent link="r_upper_arm"/><child link="r_forearm"/><origin xyz="0 0 -0.28" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.3" upper="0" velocity="5" effort="40"/></joint>
  <link name="r_hip_yaw_link">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.00205" ixy="0" ixz="0" iyy="0.00205" iyz="0" izz="0.0025"/></inertial>
  </link>
  <link name="r_hip_roll_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.0"/><inertia ixx="0.0033333333" ixy="0" ixz="0" iyy="0.0040666667" iyz="0" izz="0.0040666667"/></inertial>
  </link>
  <link name="r_thigh">
    <inertial><origin xyz="0 -0.01 -0.2" rpy="0 0 0"/><mass value="8.0"/><inertia ixx="0.1480666667" ixy="0" ixz="0" iyy="0.1480666667" iyz="0" izz="0.0261333333"/></inertial>
  </link>
  <link name="r_shin">
    <inertial><origin xyz="0 0 -0.19" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.0708333333" ixy="0" ixz="0" iyy="0.0708333333" iyz="0" izz="0.0066666667"/></inertial>
  </link>
  <link name="r_ankle">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.0008333333" ixy="0" ixz="0" iyy="0.0008333333" iyz="0" izz="0.0010666667"/></inertial>
  </link>
  <link name="r_foot">
    <inertial><origin xyz="0.03 0 -0.07" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0074" iyz="0" izz="0.009"/></inertial>
    <collision><origin xyz="0.03 0 -0.09" rpy="0 0 0"/><geometry><box size="0.24 0.12 0.02"/></geometry></collision>
  </link>
  <joint name="r_hip_yaw" type="revolute"><parent link="pelvis"/><child link="r_hip_yaw_link"/><origin xyz="0 -0.1 -0.08" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1.0" upper="0.4" velocity="6" effort="100"/></joint>
  <joint name="r_hip_roll" type="revolute"><parent link="r_hip_yaw_link"/><child link="r_hip_roll_link"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.6" upper="0.4" velocity="6" effort="160"/></joint>
  <joint name="r_hip_pitch" type="revolute"><parent link="r_hip_roll_link"/><child link="r_thigh"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.0" upper="0.7" velocity="8" effort="200"/></joint>
  <joint name="r_knee" type="revolute"><parent link="r_thigh"/><child link="r_shin"/><origin xyz="0 0 -0.45" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="0.0" upper="2.4" velocity="9" effort="300"/></joint>
  <joint name="r_ankle_pitch" type="revolute"><parent link="r_shin"/><child link="r_ankle"/><origin xyz="0 0 -0.45" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="0.8" velocity="8" effort="200"/></joint>
  <joint name="r_ankle_roll" type="revolute"><parent link="r_ankle"/><child link="r_foot"/><origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" velocity="8" effort="120"/></joint>
</robot>
