# 2012 Nissan Leaf reducer (paper Table 3, baseline): 31/17 and 74/17
gear_teeth: [31]
final_drive_teeth: 74
