# A Ray cluster for khepera runs, started with Ray's cluster launcher: `ray up tools/ray-cluster.yaml`.
# NOT TRIED: this project's machines reach no cloud. Fill in your provider (Ray's documentation lists the
# fields for AWS, GCP, Azure and your own machines), then run from the head node or with --address:
#     khepera reproduce all --backend ray --address auto
cluster_name: khepera

provider:
  type: aws                 # or gcp, azure, local (your own machines: head_ip and worker_ips)
  region: eu-west-1

max_workers: 8
idle_timeout_minutes: 10

available_node_types:
  head:
    resources: {"CPU": 0}   # the head writes the run folders; the replications run on the workers
    node_config: {InstanceType: m6i.large}
  worker:
    min_workers: 0
    max_workers: 8
    resources: {}
    node_config: {InstanceType: c6i.2xlarge}
head_node_type: head

# Every node gets the package and its dependencies from a wheel built in this checkout
# (pip wheel --no-deps . -w dist) and Python 3.11; MUJOCO_GL=egl needs no display.
file_mounts:
  /home/ubuntu/dist: ./dist
setup_commands:
  - python3.11 -m venv ~/khepera && ~/khepera/bin/pip install ~/dist/khepera_mujoco-*.whl "ray>=2.40"
head_start_ray_commands:
  - ray stop
  - ~/khepera/bin/ray start --head --port=6379 --num-cpus=0 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ray stop
  - ~/khepera/bin/ray start --address=$RAY_HEAD_IP:6379
