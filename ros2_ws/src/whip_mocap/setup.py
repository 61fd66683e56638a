from setuptools import find_packages, setup

package_name = 'whip_mocap'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'A motion capture stand-in: markers on the whip seen at a camera rate, with '
        'noise, latency and dropouts, published as PointCloud2 (the model and its node).'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mocap_node = whip_mocap:main',
        ],
    },
)
