# The README's Python example, verbatim; test_readme_example.py runs it from the repository root.
import glvl

geo_map = glvl.GeoMap("data/brighton/map/odm_orthophoto.tif")
localizer = glvl.Localizer(geo_map, "sift")  # a preset name, a config dict or a YAML file
frame = "data/brighton/frames/DJI_0024.JPG"
image = glvl.read_image(frame)  # HxWx3 uint8 in BGR order; cv2.imread(frame) gives the same
fix = localizer.localize(image, glvl.read_image_meta(frame), camera="data/brighton/camera.yaml")
truth = glvl.read_truth_csv("data/brighton/truth.csv")["DJI_0024.JPG"]
error_m = glvl.geodesic_distance((fix.lat, fix.lon), truth)
print(f"lat {fix.lat:.7f}  lon {fix.lon:.7f}  sigma {fix.sigma_m:.2f} m  error {error_m:.2f} m")
