"""Stand-in for the parts of robomimic (akolobov/robomimic, the fork PLEX's setup.py installs) that
PLEX's resnet18 image encoder and image preprocessing use: VisualCore(ResNet18Conv + SpatialSoftmax +
Linear), CropRandomizer, ObservationEncoder and the rgb observation processor."""
