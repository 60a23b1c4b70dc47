"""Stand-in for OpenCV: PLEX calls cv2.resize only for images not already image_size x image_size
(Meta-World renders 84x84) and cv2.imwrite only for evaluation videos; neither is reached here."""
