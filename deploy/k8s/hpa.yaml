# deploy/k8s/hpa.yaml - scales the replicas on CPU (generation and llvmpipe
# rendering are CPU bound). Needs the metrics-server in the cluster.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: understory
  labels:
    app.kubernetes.io/name: understory
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: understory
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    # Scale up fast on bursts of new scenes; scale down slowly (each pod's
    # scene cache is lost with it).
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 3
          periodSeconds: 30
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
