# One tracked AIS contact as the avoidance sees it (local NED frame).
uint8 THREAT_NONE=0
uint8 THREAT_LOW=1
uint8 THREAT_MEDIUM=2
uint8 THREAT_HIGH=3

uint8 SITUATION_NONE=0                # no risk of collision
uint8 SITUATION_HEAD_ON=1
uint8 SITUATION_CROSSING_GIVE_WAY=2   # contact on our starboard side: we keep clear
uint8 SITUATION_CROSSING_STAND_ON=3   # contact on our port side
uint8 SITUATION_OVERTAKING=4          # we overtake the contact: we keep clear
uint8 SITUATION_OVERTAKEN=5           # the contact overtakes us

uint32 mmsi                           # Maritime Mobile Service Identity
string name                           # vessel name, "" unknown
float64 x                             # m, local north, dead-reckoned to the header stamp
float64 y                             # m, local east
float64 vx                            # m/s, north velocity over ground
float64 vy                            # m/s, east velocity over ground
float64 radius                        # m, contact radius used (size + safety margin), > 0
float64 distance                      # m, distance from us, >= 0
float64 bearing                       # rad, [0, 2pi) compass bearing from us
float64 cpa                           # m, distance at closest point of approach, >= 0
float64 tcpa                          # s, time to CPA; < 0 = CPA already passed
uint8 threat                          # one of THREAT_*
uint8 situation                       # one of SITUATION_*
float64 age                           # s since the last AIS report, >= 0
